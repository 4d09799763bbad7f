# run 140 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0140.plant.yaml --seed 600003076
model: identified
actuator:
  gain_mm_per_s_per_v: 0.33599294944677743
  time_constant_s: 0.06508682441094875
body:
  gain_m_per_s_per_mm: 0.015253631768028863
  time_constant_s: 8.311958762677309
neutral_offset_mm: -2.9332655214398295
neutral_drift_mm_per_m: 0.0008188564289412364
sensors:
  depth_noise_m: 0.0015061768892943334
  piston_noise_mm: 0.4779732153344901
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

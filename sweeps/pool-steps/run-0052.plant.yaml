# run 52 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0052.plant.yaml --seed 1475688295
model: identified
actuator:
  gain_mm_per_s_per_v: 0.4037874518919454
  time_constant_s: 0.06581613174447039
body:
  gain_m_per_s_per_mm: 0.015946950802683303
  time_constant_s: 8.155038875670353
neutral_offset_mm: 1.2603238428666865
neutral_drift_mm_per_m: -0.036295089647379555
sensors:
  depth_noise_m: 0.0024481424509033736
  piston_noise_mm: 0.5667919807321596
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

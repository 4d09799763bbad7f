# run 39 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0039.plant.yaml --seed 610795334
model: identified
actuator:
  gain_mm_per_s_per_v: 0.3277329792027122
  time_constant_s: 0.1162980729172516
body:
  gain_m_per_s_per_mm: 0.014949984145020342
  time_constant_s: 7.917021323920609
neutral_offset_mm: 1.1644975139599247
neutral_drift_mm_per_m: 0.035653403561573926
sensors:
  depth_noise_m: 0.0030172464044304612
  piston_noise_mm: 0.469937491714171
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

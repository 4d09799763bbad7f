# run 95 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0095.plant.yaml --seed 1378167101
model: identified
actuator:
  gain_mm_per_s_per_v: 0.3802627916821214
  time_constant_s: 0.11207008848812232
body:
  gain_m_per_s_per_mm: 0.011479632863321482
  time_constant_s: 12.11216153152142
neutral_offset_mm: -0.5577681231647997
neutral_drift_mm_per_m: -0.026550926998785876
sensors:
  depth_noise_m: 0.003489848697803797
  piston_noise_mm: 0.5193283941472469
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

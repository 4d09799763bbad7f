# run 10 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0010.plant.yaml --seed 602381001
model: identified
actuator:
  gain_mm_per_s_per_v: 0.34040100596683753
  time_constant_s: 0.10874382771199687
body:
  gain_m_per_s_per_mm: 0.015160593526302092
  time_constant_s: 7.856838442525767
neutral_offset_mm: 1.3875995663780258
neutral_drift_mm_per_m: 0.019885415873941076
sensors:
  depth_noise_m: 0.0011480575067912505
  piston_noise_mm: 0.3368296609937087
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

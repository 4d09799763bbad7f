# run 30 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0030.plant.yaml --seed 788501771
model: identified
actuator:
  gain_mm_per_s_per_v: 0.31471354489391673
  time_constant_s: 0.06462838798627957
body:
  gain_m_per_s_per_mm: 0.016305663327324138
  time_constant_s: 12.937860306641262
neutral_offset_mm: 1.8725755674851097
neutral_drift_mm_per_m: -0.013586424958788729
sensors:
  depth_noise_m: 0.001067193822409922
  piston_noise_mm: 0.2648984273714883
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

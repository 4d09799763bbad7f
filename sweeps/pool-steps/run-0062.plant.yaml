# run 62 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0062.plant.yaml --seed 3104568506
model: identified
actuator:
  gain_mm_per_s_per_v: 0.3244560637528344
  time_constant_s: 0.10593312112067196
body:
  gain_m_per_s_per_mm: 0.01854566483403486
  time_constant_s: 12.227381735736458
neutral_offset_mm: -0.978377180720687
neutral_drift_mm_per_m: 0.048375946149443544
sensors:
  depth_noise_m: 0.001461469947896194
  piston_noise_mm: 0.5335358775231274
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

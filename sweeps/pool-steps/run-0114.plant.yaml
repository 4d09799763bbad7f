# run 114 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0114.plant.yaml --seed 962009318
model: identified
actuator:
  gain_mm_per_s_per_v: 0.3363413266472648
  time_constant_s: 0.11402950698058448
body:
  gain_m_per_s_per_mm: 0.012560503231733123
  time_constant_s: 8.057048814487244
neutral_offset_mm: 0.10088014842240581
neutral_drift_mm_per_m: -0.08057789598502273
sensors:
  depth_noise_m: 0.0021621905450473727
  piston_noise_mm: 0.5750519102605911
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

# run 26 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0026.plant.yaml --seed 3477124705
model: identified
actuator:
  gain_mm_per_s_per_v: 0.5742462824004027
  time_constant_s: 0.08157470182877817
body:
  gain_m_per_s_per_mm: 0.016306728038694797
  time_constant_s: 8.748834457370641
neutral_offset_mm: -1.144509371840103
neutral_drift_mm_per_m: 0.06422126965357322
sensors:
  depth_noise_m: 0.0012257803559100379
  piston_noise_mm: 0.523793604167604
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

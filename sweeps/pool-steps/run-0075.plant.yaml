# run 75 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0075.plant.yaml --seed 2024384973
model: identified
actuator:
  gain_mm_per_s_per_v: 0.5597604585394882
  time_constant_s: 0.07892856122988327
body:
  gain_m_per_s_per_mm: 0.01982977458292008
  time_constant_s: 9.165428829457996
neutral_offset_mm: -1.6618868853104531
neutral_drift_mm_per_m: 0.004255547605690219
sensors:
  depth_noise_m: 0.0026714862561489725
  piston_noise_mm: 0.5629465888457231
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

# run 51 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0051.plant.yaml --seed 1901636412
model: identified
actuator:
  gain_mm_per_s_per_v: 0.3119188420840343
  time_constant_s: 0.07322388504624364
body:
  gain_m_per_s_per_mm: 0.01638893273423135
  time_constant_s: 11.224714913678465
neutral_offset_mm: 1.9192093457031913
neutral_drift_mm_per_m: 0.02796822531992199
sensors:
  depth_noise_m: 0.003839371458429298
  piston_noise_mm: 0.297974704167534
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

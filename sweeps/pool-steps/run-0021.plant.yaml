# run 21 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0021.plant.yaml --seed 1275289012
model: identified
actuator:
  gain_mm_per_s_per_v: 0.48933759270749755
  time_constant_s: 0.11661772553428978
body:
  gain_m_per_s_per_mm: 0.011755376023517061
  time_constant_s: 8.1660572465787
neutral_offset_mm: 1.71905749777879
neutral_drift_mm_per_m: -0.06915773629810938
sensors:
  depth_noise_m: 0.0011823310169934668
  piston_noise_mm: 0.5106357117815897
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

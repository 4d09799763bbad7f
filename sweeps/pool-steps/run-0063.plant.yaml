# run 63 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0063.plant.yaml --seed 730116914
model: identified
actuator:
  gain_mm_per_s_per_v: 0.40237504393465406
  time_constant_s: 0.07821039697371214
body:
  gain_m_per_s_per_mm: 0.01279326285899239
  time_constant_s: 9.373280725283262
neutral_offset_mm: -2.6469206491579156
neutral_drift_mm_per_m: 0.029301688440351276
sensors:
  depth_noise_m: 0.001976535202807787
  piston_noise_mm: 0.23025733746548036
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

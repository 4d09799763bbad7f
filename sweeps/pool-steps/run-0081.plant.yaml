# run 81 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0081.plant.yaml --seed 1530300984
model: identified
actuator:
  gain_mm_per_s_per_v: 0.33809129760665285
  time_constant_s: 0.10480496899856251
body:
  gain_m_per_s_per_mm: 0.012229048607747386
  time_constant_s: 7.342516337008265
neutral_offset_mm: -1.3388409156912786
neutral_drift_mm_per_m: -0.060343436851233716
sensors:
  depth_noise_m: 0.0022197360139141697
  piston_noise_mm: 0.5153270814983287
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

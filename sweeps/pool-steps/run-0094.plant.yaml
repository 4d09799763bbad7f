# run 94 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0094.plant.yaml --seed 2054079734
model: identified
actuator:
  gain_mm_per_s_per_v: 0.5119636136140214
  time_constant_s: 0.06359325274454788
body:
  gain_m_per_s_per_mm: 0.01247722222226973
  time_constant_s: 10.786359625618434
neutral_offset_mm: 1.1667701796495793
neutral_drift_mm_per_m: 0.08588049241227594
sensors:
  depth_noise_m: 0.0010723361877160258
  piston_noise_mm: 0.5947993641331454
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

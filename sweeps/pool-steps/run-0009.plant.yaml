# run 9 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0009.plant.yaml --seed 2768633910
model: identified
actuator:
  gain_mm_per_s_per_v: 0.36054043755374815
  time_constant_s: 0.0657826999591164
body:
  gain_m_per_s_per_mm: 0.013319435623133175
  time_constant_s: 11.31151668563273
neutral_offset_mm: 1.5057711864497603
neutral_drift_mm_per_m: 0.04675447825983467
sensors:
  depth_noise_m: 0.001574028339364672
  piston_noise_mm: 0.2928312328121546
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

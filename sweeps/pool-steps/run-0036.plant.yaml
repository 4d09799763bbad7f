# run 36 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0036.plant.yaml --seed 1325074557
model: identified
actuator:
  gain_mm_per_s_per_v: 0.4311044698190576
  time_constant_s: 0.07241584404373734
body:
  gain_m_per_s_per_mm: 0.018723270007530147
  time_constant_s: 12.49139789115602
neutral_offset_mm: 2.0126803724219755
neutral_drift_mm_per_m: -0.04811715576900369
sensors:
  depth_noise_m: 0.001374329606407877
  piston_noise_mm: 0.5340724243053748
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

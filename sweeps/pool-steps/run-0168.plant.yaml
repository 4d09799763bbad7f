# run 168 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0168.plant.yaml --seed 1912265161
model: identified
actuator:
  gain_mm_per_s_per_v: 0.3854881434900077
  time_constant_s: 0.08573373097216669
body:
  gain_m_per_s_per_mm: 0.017715468659905545
  time_constant_s: 12.029550916665091
neutral_offset_mm: 2.761146383478968
neutral_drift_mm_per_m: 0.051111729859459415
sensors:
  depth_noise_m: 0.0013056654738652755
  piston_noise_mm: 0.5823109067638257
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

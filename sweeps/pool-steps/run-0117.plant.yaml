# run 117 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0117.plant.yaml --seed 184681363
model: identified
actuator:
  gain_mm_per_s_per_v: 0.31337849308276944
  time_constant_s: 0.07311636473007427
body:
  gain_m_per_s_per_mm: 0.016944191228191664
  time_constant_s: 9.74313939332789
neutral_offset_mm: -0.07997265364438397
neutral_drift_mm_per_m: -0.0818110656076174
sensors:
  depth_noise_m: 0.0015722037368399648
  piston_noise_mm: 0.2989206647297999
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

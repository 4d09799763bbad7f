# run 66 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0066.plant.yaml --seed 1004802380
model: identified
actuator:
  gain_mm_per_s_per_v: 0.4719083554089409
  time_constant_s: 0.09658010001152392
body:
  gain_m_per_s_per_mm: 0.014170726721388855
  time_constant_s: 7.648390104603591
neutral_offset_mm: 2.131534241801453
neutral_drift_mm_per_m: 0.010301989712038842
sensors:
  depth_noise_m: 0.001403341421747128
  piston_noise_mm: 0.165346124372641
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

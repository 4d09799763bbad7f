# run 59 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0059.plant.yaml --seed 2728700915
model: identified
actuator:
  gain_mm_per_s_per_v: 0.4043279760534341
  time_constant_s: 0.09175624077352511
body:
  gain_m_per_s_per_mm: 0.012721545253489475
  time_constant_s: 8.509160208920163
neutral_offset_mm: -0.4240422245882919
neutral_drift_mm_per_m: -0.07879873674484
sensors:
  depth_noise_m: 0.0021964680503846574
  piston_noise_mm: 0.5824958379081054
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

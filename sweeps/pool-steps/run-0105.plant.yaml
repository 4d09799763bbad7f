# run 105 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0105.plant.yaml --seed 2235687989
model: identified
actuator:
  gain_mm_per_s_per_v: 0.5272005634565058
  time_constant_s: 0.0931535127399776
body:
  gain_m_per_s_per_mm: 0.01360893852695379
  time_constant_s: 11.836490474204833
neutral_offset_mm: -0.6561609173922051
neutral_drift_mm_per_m: -0.05650411546303274
sensors:
  depth_noise_m: 0.001030522267116361
  piston_noise_mm: 0.5612697159487404
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

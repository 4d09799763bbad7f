# run 143 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0143.plant.yaml --seed 2402173240
model: identified
actuator:
  gain_mm_per_s_per_v: 0.3971926155596589
  time_constant_s: 0.07011202365072214
body:
  gain_m_per_s_per_mm: 0.01191653193383012
  time_constant_s: 9.827219387649624
neutral_offset_mm: -0.1171645072256176
neutral_drift_mm_per_m: 0.057337126414134465
sensors:
  depth_noise_m: 0.0014405556384758619
  piston_noise_mm: 0.5582769238651005
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

# run 165 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0165.plant.yaml --seed 2439396378
model: identified
actuator:
  gain_mm_per_s_per_v: 0.4435601108571081
  time_constant_s: 0.07214910658176762
body:
  gain_m_per_s_per_mm: 0.01714653853418443
  time_constant_s: 11.602926817886527
neutral_offset_mm: 2.538994569831861
neutral_drift_mm_per_m: -0.0006322956296930249
sensors:
  depth_noise_m: 0.0035546848513732265
  piston_noise_mm: 0.26082594011486204
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

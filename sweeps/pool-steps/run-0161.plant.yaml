# run 161 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0161.plant.yaml --seed 2730110802
model: identified
actuator:
  gain_mm_per_s_per_v: 0.3994375189797095
  time_constant_s: 0.08190896824222899
body:
  gain_m_per_s_per_mm: 0.011719055360429501
  time_constant_s: 10.17601112024181
neutral_offset_mm: -2.1893391023047277
neutral_drift_mm_per_m: 0.04195305971315935
sensors:
  depth_noise_m: 0.001324298227569382
  piston_noise_mm: 0.44756472813173753
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

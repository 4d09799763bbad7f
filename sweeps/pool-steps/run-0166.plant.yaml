# run 166 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0166.plant.yaml --seed 3047431153
model: identified
actuator:
  gain_mm_per_s_per_v: 0.5319547038487494
  time_constant_s: 0.06729579188694657
body:
  gain_m_per_s_per_mm: 0.019901089863883864
  time_constant_s: 9.79586071046647
neutral_offset_mm: -1.3943842151089685
neutral_drift_mm_per_m: 0.006105068653662893
sensors:
  depth_noise_m: 0.0016576007143550046
  piston_noise_mm: 0.4853946401208488
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

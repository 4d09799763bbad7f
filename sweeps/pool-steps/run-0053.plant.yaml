# run 53 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0053.plant.yaml --seed 1447738392
model: identified
actuator:
  gain_mm_per_s_per_v: 0.5599207229930964
  time_constant_s: 0.10482023592415468
body:
  gain_m_per_s_per_mm: 0.01586758198072375
  time_constant_s: 9.45000247862072
neutral_offset_mm: -1.1370337755587696
neutral_drift_mm_per_m: 0.001974242164972398
sensors:
  depth_noise_m: 0.0025112419998113765
  piston_noise_mm: 0.5183393005662627
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

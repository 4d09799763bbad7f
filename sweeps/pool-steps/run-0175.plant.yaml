# run 175 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0175.plant.yaml --seed 1033395467
model: identified
actuator:
  gain_mm_per_s_per_v: 0.3782493124475827
  time_constant_s: 0.06414302609242876
body:
  gain_m_per_s_per_mm: 0.013170659492339917
  time_constant_s: 9.11696194690241
neutral_offset_mm: 2.396135242943691
neutral_drift_mm_per_m: 0.09802314962774858
sensors:
  depth_noise_m: 0.002204519849595019
  piston_noise_mm: 0.2765136850722562
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

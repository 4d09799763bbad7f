# run 167 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0167.plant.yaml --seed 3347260500
model: identified
actuator:
  gain_mm_per_s_per_v: 0.3303265827628793
  time_constant_s: 0.08249609873935898
body:
  gain_m_per_s_per_mm: 0.017672857781620303
  time_constant_s: 9.932459075146543
neutral_offset_mm: -0.3066665151081954
neutral_drift_mm_per_m: -0.003896095911157693
sensors:
  depth_noise_m: 0.003109406637963997
  piston_noise_mm: 0.336847196001593
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

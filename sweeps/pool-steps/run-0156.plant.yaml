# run 156 of: profiler sweep missions/pool-steps.yaml --plants missions/sweep-plants.yaml --seed 0 (profiler 0.1.0)
# re-run it alone: profiler simulate missions/pool-steps.yaml --plant sweeps/pool-steps/run-0156.plant.yaml --seed 488482755
model: identified
actuator:
  gain_mm_per_s_per_v: 0.4172624621791908
  time_constant_s: 0.07567277802103585
body:
  gain_m_per_s_per_mm: 0.016649613640829255
  time_constant_s: 12.639351307689259
neutral_offset_mm: 1.9506414781515513
neutral_drift_mm_per_m: 0.053627151350418206
sensors:
  depth_noise_m: 0.001204747985645634
  piston_noise_mm: 0.24167999813762842
  depth_resolution_m: 0.002
water:
  bottom_m: 5.0

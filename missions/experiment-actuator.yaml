# Experiment 1 of Carneiro et al. 2023 (§3.2, Figure 7), for `profiler identify`: open-loop
# voltage steps of ±2.5, ±5, ±7.5 and ±10 V, each from rest at -20 mm (positive voltage) or
# +20 mm (negative) until the piston has travelled 40 mm, then 0 V. Each actuator_step first
# moves the piston to its start with the inner loop, rests 3 s at 0 V, steps, and records 3 s
# at 0 V after: the rests fix the positions the fit starts from and ends at, which is where
# the 90 ms time constant shows (as a lag of K_x u tau_x, 0.4 mm at 10 V, under 0.3 mm of
# noise). The set is flown three times: the time constant comes out within about 3 % (95 %).
#
# The float is not depth-controlled meanwhile: heavy with the piston in, it sinks to the pool's
# bottom and rises again; run it in the 5 m pool (max_depth_m 6 lets it rest on the bottom) or
# with the float held at the surface. At depth the water pressure slows the piston by about
# 0.03 mm/s per metre (eq. 3, k_z z): shallow is better.
name: experiment-actuator
limits:
  max_depth_m: 6.0
  max_duration_s: 1800
segments:
  - repeat: 3
    segments:
      - actuator_step: {voltage_v: -2.5, rest_s: 3, tail_s: 3}   # from +20 mm
      - actuator_step: {voltage_v: 2.5, rest_s: 3, tail_s: 3}    # from -20 mm
      - actuator_step: {voltage_v: -5.0, rest_s: 3, tail_s: 3}
      - actuator_step: {voltage_v: 5.0, rest_s: 3, tail_s: 3}
      - actuator_step: {voltage_v: -7.5, rest_s: 3, tail_s: 3}
      - actuator_step: {voltage_v: 7.5, rest_s: 3, tail_s: 3}
      - actuator_step: {voltage_v: -10.0, rest_s: 3, tail_s: 3}
      - actuator_step: {voltage_v: 10.0, rest_s: 3, tail_s: 3}
  - surface: {timeout_s: 300}

# Experiment 2 of Carneiro et al. 2023 (§3.2, Figure 8), for `profiler identify`: piston steps
# from the neutral position to ±9, ±13, ±17 and ±21 mm, the float recorded until it reaches
# the surface or the bottom. Each piston_step holds the piston with the inner loop alone (no
# depth loop): 2 s at the neutral position the brain has learnt, then at neutral + step_mm.
# A rising trial starts at 4 m and ends shallower than 0.3 m; a sinking one starts at 1 m and
# ends deeper than 4.5 m: about 3.7 m of free motion each, 20 to 40 s, two to four times the
# body's 10 s time constant, so that gain and time constant separate. Between trials the float
# surfaces and dives again from rest, and holds 20 s before the next step.
#
# In the 5 m pool: a sinking trial's float goes on down after its end while the piston comes
# back out, and may touch the bottom (as in the paper); max_depth_m 6 allows it.
name: experiment-body
limits:
  max_depth_m: 6.0
  max_duration_s: 3600
segments:
  - dive: {depth_m: 4.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: 9, stop_depth_m: 4.5}      # rises: ends at the surface
  - surface: {timeout_s: 300}
  - dive: {depth_m: 1.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: -9, stop_depth_m: 4.5}     # sinks: ends at 4.5 m
  - surface: {timeout_s: 300}
  - dive: {depth_m: 4.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: 13, stop_depth_m: 4.5}
  - surface: {timeout_s: 300}
  - dive: {depth_m: 1.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: -13, stop_depth_m: 4.5}
  - surface: {timeout_s: 300}
  - dive: {depth_m: 4.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: 17, stop_depth_m: 4.5}
  - surface: {timeout_s: 300}
  - dive: {depth_m: 1.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: -17, stop_depth_m: 4.5}
  - surface: {timeout_s: 300}
  - dive: {depth_m: 4.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: 21, stop_depth_m: 4.5}
  - surface: {timeout_s: 300}
  - dive: {depth_m: 1.0}
  - hold: {duration_s: 20}
  - piston_step: {step_mm: -21, stop_depth_m: 4.5}
  - surface: {timeout_s: 300}

# The reference simulation (tests/test_reference.py): every segment kind the mission format
# has (actuator_step, dive, hold, piston_step, profile, surface), plus a repeat block, a dive
# at a limited speed (flown as a profile), a hold at a given depth, a profile up to the surface
# and a surface that stays; one hold long enough for the hold's own loop (after the arrival's).
# Short, so that the test takes a few seconds. Flown at seed 0 on
# the default plant with the default float and the default controller.
name: reference
limits:
  max_depth_m: 4.0
  max_duration_s: 700
segments:
  - actuator_step: {voltage_v: 5.0, start_mm: -5, travel_mm: 10, rest_s: 1, tail_s: 1}
  - dive: {depth_m: 1.0, timeout_s: 120}
  - repeat: 2
    segments:
      - hold: {duration_s: 2}
  - piston_step: {step_mm: 9, stop_depth_m: 2.0, surface_stop_m: 0.5, rest_s: 1, duration_s: 4}
  - dive: {depth_m: 1.3, speed_m_s: 0.1}
  - hold: {depth_m: 1.2, duration_s: 45}
  - profile: {to_depth_m: 0, speed_m_s: 0.1}
  - surface: {timeout_s: 120, hold_s: 2}

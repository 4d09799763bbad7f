# An hour in the pool: six profiling cycles, for the speed benchmark (benchmarks/speed.py).
name: hour
limits:
  max_depth_m: 4.5
  max_duration_s: 4000
segments:
  - repeat: 6
    segments:
      - dive: {depth_m: 2.0, timeout_s: 300}
      - hold: {duration_s: 300}
      - profile: {to_depth_m: 4.0, speed_m_s: 0.05}
      - hold: {duration_s: 150}
      - surface: {timeout_s: 300}

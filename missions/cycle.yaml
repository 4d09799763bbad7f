# A profiling cycle in the pool, twice: dive, hold, a slow transect down, hold, surface.
# No controller named: the project's default.
name: cycle
limits:
  max_depth_m: 4.5
  max_duration_s: 3600
segments:
  - repeat: 2
    segments:
      - dive: {depth_m: 1.5, timeout_s: 300}
      - hold: {depth_m: 1.5, duration_s: 120}
      - profile: {to_depth_m: 3.5, speed_m_s: 0.05}
      - hold: {duration_s: 60}
      - surface: {timeout_s: 300}

name: x
limits: {max_depth_m: 1.0e300, max_duration_s: 1.0e300}
segments:
  - repeat: 1000000000
    segments: [{dive: {depth_m: 1.0e-300, timeout_s: 1.0e300}}]

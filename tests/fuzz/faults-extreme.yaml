faults:
  - {kind: depth_spike, at_s: 1.0e300, magnitude_m: 1.0e300}
  - {kind: leak, at_s: 0, rate_mm_per_min: 1.0e-300}
  - {kind: link_silence, at_s: -1, duration_s: 1.0e300}
  - {kind: nosuch, at_s: 1}

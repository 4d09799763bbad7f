# The paper's PI pool trials (Carneiro et al. 2023, Figure 10): depth steps of 1-2 m in a
# 5 m pool with the PI of Table 1, each held long enough to see it settle.
name: pool-steps
controller: pi
limits:
  max_depth_m: 4.5
  max_duration_s: 1800
segments:
  - dive: {depth_m: 1.0, timeout_s: 300}
  - hold: {duration_s: 60}
  - dive: {depth_m: 2.0, timeout_s: 300}
  - hold: {duration_s: 60}
  - dive: {depth_m: 3.5, timeout_s: 300}
  - hold: {duration_s: 60}
  - dive: {depth_m: 2.5, timeout_s: 300}
  - hold: {duration_s: 60}
  - surface: {timeout_s: 300}

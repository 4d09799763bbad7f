# The paper's Figure 11 trial: from about 3.7 m up to 1.5 m with the PI of Table 1, held
# long enough to see the steady-state error (the paper: within ±0.02 m) and the integrator
# settle on the neutral piston position (Figure 12). The float gets to 3.7 m in two steps: the
# PI overshoots a third of a step (§4.2), and straight from the surface that passes 4.5 m.
name: pool-fig11
controller: pi
limits:
  max_depth_m: 4.5
  max_duration_s: 1800
segments:
  - dive: {depth_m: 2.5, timeout_s: 400}
  - dive: {depth_m: 3.7, timeout_s: 400}
  - hold: {duration_s: 30}
  - dive: {depth_m: 1.5, timeout_s: 400}
  - hold: {duration_s: 300}
  - surface: {timeout_s: 300}

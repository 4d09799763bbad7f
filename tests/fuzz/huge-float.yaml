depth_m: 1e400
neutral_piston_mm: -1e400

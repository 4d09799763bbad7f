depth_m: .nan
neutral_piston_mm: .inf

depth_m: 1:30
neutral_piston_mm: 0o17
neutral_drift_mm_per_m: 0x1F
uncertainty_mm: 1e-8

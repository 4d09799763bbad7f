depth_m: 1.0e300
neutral_piston_mm: -1.0e300
neutral_drift_mm_per_m: 1.0e-300
uncertainty_mm: 1.0e300

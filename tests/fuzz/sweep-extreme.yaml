body.time_constant_s: {uniform: [1.0e-300, 1.0e300]}
actuator.gain_mm_per_s_per_v: {log_uniform: [1.0e-300, 1.0e300]}

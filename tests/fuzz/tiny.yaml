body: {gain_m_per_s_per_mm: 1.0e-300}
actuator: {time_constant_s: 1.0e-6}
sensors: {rate_hz: 1.0e-6}

link_timeout_s: 1.0e300
surface_timeout_s: 1.0e300
safety: {not_rising_after_s: 1.0e300}

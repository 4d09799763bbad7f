actuator: !custom {time_constant_s: 1}

actuator: &a {x: *a}

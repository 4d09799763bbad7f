tracking: {plan_step_s: 1.0e6}
body: {time_constant_s: 1.0e6}

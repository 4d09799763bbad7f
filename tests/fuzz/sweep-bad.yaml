body: {time_constant_s: {normal: {mean: 1.0e300, std: 1.0e300}}}
water.bottom_m: {choice: [[1, 2], {a: 1}]}

# A plant spec for `profiler sweep`: the paper's identified float (docs/model.md) with the
# model error a deployment must survive: the actuator's and the body's gains and time
# constants within ±30 % of eq. 9 and 10, an unknown neutral offset within ±3 mm, sensor noise
# between half and twice the paper's figures. The float configuration (what the brain
# believes) stays the paper's, so every run flies with a model that is wrong by that much.
#
#   profiler sweep missions/pool-steps.yaml --plants sweeps/pool-plants.yaml --runs 200 --workers 2 --out sweeps/pool-steps
#
# Any plant-file key may be a distribution: {uniform: [low, high]}, {loguniform: [low, high]},
# {normal: {mean: M, std: S, min: A, max: B}} (min, max optional: truncated), {choice: [a, b]};
# anything else is a fixed value, as in a plant file. Dotted keys and nested mappings are the same.
model: identified
actuator.gain_mm_per_s_per_v: {uniform: [0.311, 0.577]}    # 0.444 ± 30 % (eq. 9)
actuator.time_constant_s: {uniform: [0.063, 0.117]}        # 0.09 ± 30 % (eq. 9)
body.gain_m_per_s_per_mm: {uniform: [0.01092, 0.02028]}    # 0.0156 ± 30 % (eq. 10)
body.time_constant_s: {uniform: [7.07, 13.13]}             # 10.1 ± 30 % (eq. 10)
neutral_offset_mm: {normal: {mean: 0.0, std: 1.5, min: -3.0, max: 3.0}}  # untold x_n at the surface
neutral_drift_mm_per_m: {uniform: [-0.1, 0.1]}             # a little hull compressibility
sensors:
  depth_noise_m: {loguniform: [0.001, 0.004]}              # 2 mm / 2 to 2 mm x 2 (Bar30)
  piston_noise_mm: {loguniform: [0.15, 0.6]}               # 0.3 mm / 2 to x 2 (FESTO, §4.2)
  depth_resolution_m: 0.002                                # the Bar30's 0.2 mbar, fixed
water:
  bottom_m: 5.0                                            # the test pool

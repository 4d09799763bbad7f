# The paper's float (Carneiro et al. 2023): every key of a float configuration, with its
# default, its unit and where the value comes from. This is what the brain believes when no
# --config is given; copy this file to describe your own float, and change what you measured
# (profiler identify writes actuator: and body:, profiler bench --calibrate-piston the
# serial: piston keys, profiler calibrate the calibration file named in calibration:).
#
#   profiler preflight missions/cycle.yaml --hal sim --config floats/paper.yaml
model: identified  # model the parameters describe
actuator:  # Piston drive, eq. 9: tau_x dv/dt + v = K_x u, v = dx/dt.
  gain_mm_per_s_per_v: 0.444  # K_x, mm/s per V (eq. 9)
  time_constant_s: 0.09  # tau_x, s (eq. 9)
  max_voltage_v: 14.0  # |u| limit, V (§2: 14 V supply)
  travel_mm: [-25.0, 25.0]  # piston end stops, mm (§2: about ±350 cm³ over ±25 mm)
body:  # Vertical motion of the float, eq. 10: tau_b dw/dt + w = -K_b (x - x_n).
  gain_m_per_s_per_mm: 0.0156  # K_b, m/s per mm, a magnitude: piston out makes the float rise (eq. 10)
  time_constant_s: 10.1  # tau_b, s (eq. 10)
sensors:  # Depth (Bar30, I2C) and piston (FESTO SDAT-MHS, analog) sensors, §2 and §3.2.
  rate_hz: 50.0  # sample rate, Hz (§3.2: 50 Hz)
  depth_noise_m: 0.002  # depth noise standard deviation, m
  depth_resolution_m: 0.002  # depth quantisation, m (§2: 0.2 mbar, about 2 mm)
  piston_noise_mm: 0.3  # piston noise standard deviation, mm (§4.2: noisy)
neutral_offset_mm: 0.0  # believed x_n at the surface before calibration, mm (the paper assumes 0)
neutral_drift_mm_per_m: 0.0  # believed d x_n / dz, mm/m
estimation:  # the Kalman filters (profiler.brain.estimation): process noise is what the model misses
  depth_accel_psd_m2_s3: 1.0e-6  # white vertical acceleration the body model misses, m²/s³
  neutral_psd_mm2_s: 0.01  # random walk of the neutral piston position, mm²/s: learns an untold offset of a few mm in about 20 s
  neutral_prior_mm: 1.0  # standard uncertainty of the believed neutral position before the float has moved, mm (a calibration sets its own)
  neutral_drift_prior_mm_per_m: 0.5  # standard uncertainty of the believed drift, mm/m: a move of dz m leaves x_n there known less well by this times dz
  piston_accel_psd_mm2_s3: 100.0  # white piston acceleration the actuator model misses while driven, mm²/s³
  piston_still_psd_mm2_s3: 0.01  # ... while the voltage is under still_below_v: an undriven piston does not move, mm²/s³
  still_below_v: 0.5  # the piston counts as undriven under this voltage, V
  piston_load_psd_v2_s: 1.0e-7  # the load on the piston (the water pressure of eq. 7), as the voltage the motor spends on it: a random walk of this PSD, V²/s (README, the controller: holding on the physical plant 2.4 -> 1.0 mm RMS at 2 m, 4.4 -> 1.7 mm after a dive to 3 m); 0: no load state, eq. 9 as identified
  neutral_min_depth_m: 0.05  # the neutral position is learnt only deeper than this, m: at the surface the float is held up, not neutral
  neutral_stop_margin_mm: 0.0  # the neutral position is learnt only with the piston further than this from an end stop, mm (0: also against a stop, under control)
  neutral_max_speed_m_s: 0.02  # ... and only while the estimated vertical speed is under this, m/s, until the float's own moves confirm the body model
  first_move_one_way: true  # ... except in the float's first move: learnt at speed too, only as the weight that brakes the move sooner
  first_move_gain: 2.0  # ... and this many times as fast as the filter's design learns it
  gate_sigma: 6.0  # a reading this many innovation sigmas off is an outlier
  reacquire_after: 25  # ... unless this many in a row: then it is followed
tracking:  # the project's controller (profiler.brain.tracking): a planned move plus feedback
  plan_voltage_fraction: 0.65  # the plan uses this share of max_voltage_v; the rest is the feedback's (an actuator 30 % slower than believed can still follow)
  replan_error_m: 0.05  # replan from where the float is when it is this far from the plan, m
  replan_interval_s: 3.0  # ... but not more often than this, s
  replan_overshoot_fraction: 0.02  # when no move without overshoot fits (the float is behind its plan), the replan may pass the target by this share of the remaining move
  plan_travel_reserve_mm: 1.5  # the plan keeps this far from the end stops, mm
  plan_step_s: 0.2  # the plan's voltage is held at least this long, s
  plan_steps: 40  # longer moves hold each voltage longer, to keep about this many steps (the LP's size)
  track_bandwidth_rad_s: 0.2  # depth loop natural frequency while moving, rad/s
  hold_bandwidth_rad_s: 0.25  # depth loop natural frequency while holding, rad/s
  damping: 0.9  # depth loop damping ratio while moving
  arrival_bandwidth_rad_s: 0.5  # depth loop natural frequency after a move, before the hold's, rad/s
  arrival_s: 20.0  # how long the arrival's loop lasts after a move's plan ends, s
  arrival_smoothing_s: 1.0  # while arriving, the piston command is low-passed with this time constant, s
  hold_damping: 0.7  # depth loop damping ratio while holding
  inner_kp_v_per_mm: 15.44  # piston loop gain, V/mm (Table 1's C_x)
  hold_smoothing_s: 1.1  # while holding, the piston command is low-passed with this time constant, s (each stage): piston travel is energy
  hold_smoothing_poles: 2  # ... in this many first-order stages (less lag at the loop's 0.3 rad/s than one)
learning:  # what the brain learns of its float in flight (profiler.brain.learning)
  enabled: true  # learn the actuator's and the body's gains in flight and plan with them
  learn_drift: true  # ... and the neutral position's change with depth, from hovers at depths at least 0.8 m apart (profiler.brain.learning.DriftFit)
  actuator_block_s: 0.5  # block length of the actuator fit, s (several tau_x of eq. 9)
  body_block_s: 1.0  # block length of the body fit, s (a tenth of tau_b, eq. 10)
  memory_s: 900.0  # the fits forget data older than about this, s
  min_depth_m: 0.03  # learn the body only deeper than this, m: at the surface the float is held up (and waves move it)
  stop_margin_mm: 1.5  # learn only with the piston further than this from an end stop, mm
  min_actuator_move: 0.5  # an actuator block counts when the unit-gain model moved the piston at least this much, mm/V
  min_body_speed_m_s: 0.01  # a body block counts when the float moved at least this fast, m/s
  prior_uncertainty: 0.5  # before any data the configuration's gains and time constants are believed within this share (one standard deviation): the fits' prior
  neutral_prior_mm: 1.0  # ... and the neutral position within this, mm
  quadratic_drag_sigmas: 3.0  # the body's drag is taken to grow with its speed (eq. 4's k_d w|w|) once the fit's quadratic term is this many standard deviations below 0; until then eq. 10's drag alone, which a float with linear drag learns sooner (profiler.brain.learning.ModelLearner)
  plan_drag_sigmas: 0.0  # moves are planned on the body with the drag at the low end of what is known: tau_b this many standard deviations longer (profiler.brain.learning.planning_body)
  plan_rel_uncertainty: 0.25  # a body model this well known (the acceleration per mm, K_b / tau_b) replans the move under way, before it is known well enough to filter and hold with
  max_rel_uncertainty: 0.08  # an estimate is used once its standard uncertainty is at most this share of it
  max_factor: 3.0  # learnt values are kept within this factor of the configuration's
  min_change: 0.05  # the brain switches to a new estimate only when it differs by more than this share from the one it flies with
safety:  # Thresholds of the safety supervisor (profiler.brain.supervisor); docs/faults.md.
  frozen_after_s: 0.5  # a noisy reading unchanged this long is frozen, s (2 mm noise on a 2 mm step: 25 equal samples happen about once in 1e10)
  depth_range_margin_m: 1.0  # a depth reading above the surface by more than this is out of range, m
  piston_range_margin_mm: 3.0  # a piston reading this far outside the travel is out of range, mm
  stall_window_s: 1.0  # command-versus-motion check window, s
  stall_min_move_mm: 2.0  # checked only when the actuator model moved the piston at least this much in the window, mm
  stall_fraction: 0.2  # a piston that moved less than this share of what was asked is stalled
  neutral_window_s: 60.0  # the neutral estimate's rate is measured over this, s (while holding)
  max_neutral_rate_mm_per_min: 2.0  # abort when the neutral estimate moves faster while holding, mm/min (a leak of 0.5 mm/min is followed)
  neutral_margin_mm: 1.0  # abort and drop the weight when the neutral position is this close to the high stop, mm
  not_rising_after_s: 30.0  # at full buoyancy (surfacing, or after an abort), drop the weight if the depth readings do not show the float rising by then, s
  rising_speed_m_s: 0.01  # ... rising means faster upward than this, m/s
  rising_window_s: 10.0  # ... over this window of depth readings (the change of their median between its halves), s
  ascent_timeout_s: 90.0  # at full buoyancy, drop the weight when no surfacing can be confirmed by then (readings missing or frozen: a float that cannot be seen rising is let go in bounded time), s; at most 0.8 surface_timeout_s, so that it goes before the run gives up
paper:  # the paper's cascade (Figure 9), Table 1's gains, its signs (e = z_t - z)
  inner_kp_v_per_mm: 15.44  # C_x proportional gain, V/mm (Table 1)
  kp_mm_per_m: -9.71  # C_z proportional gain, mm/m (Table 1)
  ki_mm_per_m_s: -0.06475  # C_z integral gain, mm/(m s) (Table 1)
  kd_mm_s_per_m: -32.27  # C_z derivative gain (PID only), mm s/m (Table 1)
limits:  # Mission limits; a mission's own `limits:` override these.
  max_depth_m: 100.0  # abort deeper than this, m (§2: the float's 100 m rating)
  max_duration_s: 3600.0  # abort a mission running longer, s
settle:  # When a dive is done: inside the band with a slow estimated speed for a while.
  band_fraction: 0.05  # band half-width / target depth (§4.2: ±5 %)
  max_speed_m_s: 0.01  # estimated |w| below this, m/s
  duration_s: 10.0  # both true for this long, s
surface_threshold_m: 0.2  # at the surface when shallower, m
surface_duration_s: 10.0  # ... for this long, s
water_density_kg_m3: 997.0  # turns pressure into depth, kg/m³ (997: fresh water, the pool; about 1025 at sea)
dive_timeout_s: 600.0  # timeout of a dive that gives none, s
surface_timeout_s: 600.0  # timeout of a surface segment that gives none, s
link_timeout_s: 0.2  # abort after no depth reading for this long, s (a few ticks)
calibration: null  # calibration file, relative to this file
calibrate:  # profiler calibrate's settings (profiler.tools.calibration)
  depth_m: 2.0  # depth to calibrate at when no --depth is given, m (mid-water in the 5 m test pool, §2)
  target_uncertainty_mm: 0.05  # converged once the estimate's standard uncertainty is at most this, mm (half of 's 0.1 mm: the truth within about 2 sigma)
  min_window_s: 20.0  # the estimate uses at least this much of the hold, s
  window_step_s: 5.0  # the windows tried start this far apart from the hold's start, s
  evaluate_every_s: 1.0  # the estimate is recomputed this often while holding, s
  hold_timeout_s: 300.0  # no convergence after this long holding a depth: exit 4, s (expects 120 s)
  dive_timeout_s: 300.0  # the dive to each depth aborts after this long, s
  surface_timeout_s: 300.0  # timeout of the final surface segment, s
  hold_tolerance_m: 0.1  # the float holds the depth while its estimated depth is this close to the target, m (the ±5 % band at 2 m)
  hold_lost_s: 10.0  # further off than hold_tolerance_m for this long: it cannot hold, exit 4, s
  body_model_uncertainty: 0.3  # relative uncertainty of the believed body model's inertia tau_b / K_b (eq. 10; 's ±30 % model error)
  hover_damping_fraction: 0.5  # share of eq. 10's linear damping a hovering float has: between 0 (quadratic drag, ) and 1 (eq. 10); the rest is counted as uncertainty
serial:  # the serial link and the I/O board's calibration (profiler run --hal serial)
  baud_rate: 115200  # UART speed, baud (firmware/profiler_io/board.h)
  connect_timeout_s: 5.0  # wait this long for the firmware at open, s: the Uno resets when its port opens and its bootloader takes 1-2 s
  missing_after_periods: 2.0  # a sample is missing when no telemetry came this many periods after the last (2: one period overdue; USB serial bridges deliver in bursts)
  surface_samples: 25  # readings averaged (median) at start for the surface pressure
  surface_pressure_pa: null  # absolute pressure at the surface, Pa; null: measured at start
  gravity_m_s2: 9.80665  # g, m/s² (standard gravity)
  piston_zero_counts: 512.0  # ADC counts at piston 0 mm (nominal: 0.5-4.5 V over the travel)
  piston_counts_per_mm: 16.4  # ADC counts per mm, + = out (nominal: 820 counts over 50 mm)
  supply_voltage_v: 14.0  # motor supply, V: duty = voltage / supply (14 V)
  watchdog_s: 0.5  # the firmware's watchdog, s (0.5 s)
  full_travel_s: 12.0  # open-loop failsafe drive time when the position sensor fails, s
  reconnect_interval_s: 0.5  # try to reopen a lost port this often, s
  link_lost_s: 30.0  # raise LinkLost after no valid telemetry for this long, s
  write_timeout_s: 0.05  # give up a write after this long, s (counted, not raised)
  max_backlog_frames: 25  # queued telemetry beyond this is dropped as late (the loop fell behind)
  clock_slack_s: 1.0  # the board's clock may run this far ahead of what the host's clock and the sequence numbers explain before a frame is a clock jump (a fault), s
  max_clock_rate: 10.0  # the board's clock may run at most this many times faster than the host's (a board that runs on alone while the host is stalled)
link:  # when the serial link cannot be trusted: abort (profiler.brain.link)
  window_s: 1.0  # the window the fractions are counted over, s
  max_bad_fraction: 0.5  # abort when more of the telemetry frames in the window were bad or lost
  max_rejected_fraction: 0.5  # abort when the board rejected more of our commands in the window
  abort_on_failsafe: true  # abort when the firmware's watchdog has taken over
  abort_on_device_reset: true  # abort when the firmware restarted

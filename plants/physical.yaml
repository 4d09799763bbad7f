# The physical plant (eq. 3, 4 of Carneiro et al. 2023): the actuator feels the water pressure
# on the piston and viscous friction, the body has quadratic drag. With the defaults below it
# reproduces the identified model (eq. 9, 10) over the paper's experiments, but a hovering
# float has almost no damping: what holding and calibration must also be shown on.
#
#   profiler simulate missions/cycle.yaml --plant plants/physical.yaml
model: physical
physical: {}            # eq. 3, 4 in SI: every key's default (sim/physical.py lists them with sources)
water:
  bottom_m: 5.0         # the 5 m test pool (§2), m

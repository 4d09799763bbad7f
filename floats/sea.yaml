# A sea-going variant of the paper's float: the same hardware (actuator, body, sensors: the
# paper's identified values, the defaults) in seawater, with the limits and timeouts of a
# profile to 90 m. Only what differs from floats/paper.yaml is written; every other key
# keeps its default (floats/paper.yaml lists them all, with units and sources).
#
#   profiler preflight MISSION.yaml --config floats/sea.yaml --water-depth 200
water_density_kg_m3: 1025.0   # turns pressure into depth, kg/m³: seawater at 35 PSU, about 10 °C (fresh water, the pool: 997)
limits:
  max_depth_m: 95.0           # abort deeper than this, m: 5 m inside the float's 100 m rating (the paper, §2)
  max_duration_s: 14400.0     # abort a mission running longer, s: four hours at sea
surface_threshold_m: 0.5      # at the surface when shallower, m: swell moves a surfaced float by a few decimetres
surface_duration_s: 20.0      # ... for this long, s: longer than a wave period
dive_timeout_s: 1800.0        # timeout of a dive that gives none, s: 90 m at about 0.1 m/s, settled, with margin
surface_timeout_s: 1800.0     # timeout of a surface segment that gives none, s: the same way up
calibrate:
  depth_m: 10.0               # calibrate below the waves' reach, m

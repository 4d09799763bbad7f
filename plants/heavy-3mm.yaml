# The paper's float, 3 mm heavy: its true neutral piston position is +3 mm (piston out), which
# the brain does not know until it learns it or is calibrated (the default float
# configuration believes 0 mm). The plant for rehearsing profiler calibrate:
#
#   profiler calibrate --plant plants/heavy-3mm.yaml --out cal.yaml --log cal.mcap
#   profiler simulate missions/cycle.yaml --plant plants/heavy-3mm.yaml --calibration cal.yaml
neutral_offset_mm: 3.0        # true x_n at the surface, mm
neutral_drift_mm_per_m: 0.0   # hull compression would make this positive, mm/m

# A fault scenario: the piston stops moving 60 s into the mission, while the float is down.
# The supervisor sees the command-versus-motion mismatch, aborts to the surface and, if the
# piston is stuck too far in for the float to rise, releases the drop weight. The run exits
# with status 3; its summary names the fault, the abort's cause and the drop weight.
#
#   profiler simulate missions/cycle.yaml --plant plants/piston-stall.yaml
faults:
  - {kind: piston_stall, at_s: 60}

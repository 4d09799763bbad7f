"""The flight loop around the brain, on the float's host (or the laptop that simulates or
replays it): what `profiler run`, `simulate`, `calibrate` and `replay` fly with.

By job:

- `runner`   `fly`: HAL -> brain -> HAL -> sink, every tick, until the mission ends
- `timing`   a real-time loop's latency and jitter, on the host's monotonic clock
- `metrics`  how each segment went (settling, overshoot, holding), a sink fed every tick
- `status`   a one-line status of a running mission, for a display or a progress bar
- `live`     the live view: the log's topics served as they are written (Foxglove)

It imports the brain and the log; the brain imports none of it (the brain reads no clock and
writes nothing).
"""

"""Profiler: the brain of an autonomous profiling float, and what flies, logs and studies it
(docs/design.md#architecture). Each may import those after it, never those before:

- `cli`      the `profiler` command: one module per command, and the composition
- `tools`    the bench, the pre-flight checks, the calibration, the report, plots, export,
             replay, identification and sweeps
- `flight`   the tick loop around the brain, its timing, metrics, status and live view
- `log`      the run log (MCAP): its topics, writer, reader, background writer, and the sinks
- `brain`    what runs on the float every tick, and what it is configured with
"""

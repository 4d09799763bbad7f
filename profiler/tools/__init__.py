"""The tools around a flight: before it (the bench, the pre-flight checks, the calibration),
after it (the report, the plots, the CSV export, the replay, the identification) and over many
(the sweep). They read logs and files and fly the brain through profiler.flight; the brain and
the flight loop import none of them.

By job:

- `bench`          the float on the bench: its board, its readings, a jog, the transmitter
- `preflight`      will this mission, on this float, with this calibration, succeed?
- `calibration/`   the neutral-buoyancy calibration: its file, its estimator, its routine
- `report`         what a logged run asked and what happened
- `plot`           figures of a run log (matplotlib)
- `export`         one CSV file per topic of a run log
- `replay`         today's brain over the samples recorded in a log
- `identify/`      the model identified from the experiments' logs (with `plot`, its figures)
- `sweep/`         one mission over many simulated plants drawn from distributions
"""

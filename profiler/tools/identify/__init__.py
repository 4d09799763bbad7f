"""Model identification from the experiment trials in run logs (`profiler identify`, §3.2).

The logs' /mission/event `trial_start` and `trial_end` marks (profiler.brain.experiment) delimit
each trial; /float/state gives its input and output at every tick:

- actuator_step trials (experiment 1) identify eq. 9, X(s)s = K_x / (tau_x s + 1) U(s): input
  the commanded voltage u (held over each sample period, as the HAL applies it), output the
  measured piston position x.
- piston_step trials (experiment 2) identify eq. 10, Z(s)s = -K_b / (tau_b s + 1) (X(s) - x_n):
  input the measured piston position (linear between samples), output the measured depth z;
  the neutral position x_n is fitted too (the paper assumed 0).

By job:

- `trials`          the trials in a log (the trial marks, their parameters, their samples)
- `screening`       which trials can be fitted, and where a trial is cut
- `models`          the first-order models' exact responses, the fit's results, the NRMSE fit
- `fit`             the output-error fit and its confidence intervals
- `identification`  all of it over several logs, and the sensors' noise
- `report`          the model file, the JSON numbers, the cautions and the printed summary

Pure functions and frozen results: no printing, no files (the CLI reads and writes).
Everything is importable from `profiler.tools.identify` itself.
"""
from __future__ import annotations

from profiler.tools.identify.fit import (
    ACTUATOR_TAU_BOUNDS_S,
    BODY_TAU_BOUNDS_S,
    PRESSURE_MIN_DEPTH_SPAN_M,
    depth_span_m,
    fit_model,
)
from profiler.tools.identify.identification import (
    Identification,
    depth_noise_m,
    identify,
    piston_noise_mm,
)
from profiler.tools.identify.models import (
    Estimate,
    ModelFit,
    TrialFit,
    centred_velocity,
    fit_pct,
    free_response,
    held_response,
    ramp_response,
)
from profiler.tools.identify.report import as_dict, cautions, model_yaml, summary
from profiler.tools.identify.screening import screen
from profiler.tools.identify.trials import (
    ACTUATOR,
    BODY,
    Found,
    IdentifyLimits,
    Trial,
    find_trials,
    parse_reason,
)

__all__ = ["ACTUATOR", "ACTUATOR_TAU_BOUNDS_S", "BODY", "BODY_TAU_BOUNDS_S", "Estimate", "Found",
           "Identification", "IdentifyLimits", "ModelFit", "PRESSURE_MIN_DEPTH_SPAN_M", "Trial",
           "TrialFit", "as_dict", "cautions", "centred_velocity", "depth_noise_m",
           "depth_span_m", "find_trials", "fit_model", "fit_pct", "free_response",
           "held_response", "identify", "model_yaml", "parse_reason", "piston_noise_mm",
           "ramp_response", "screen", "summary"]

"""All of it: the trials of several logs found, screened and fitted, and the sensors' noise."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from common.errors import Problem
from profiler.brain.config import FloatConfig
from profiler.tools.identify.fit import depth_span_m, fit_model
from profiler.tools.identify.models import ModelFit
from profiler.tools.identify.screening import screen
from profiler.tools.identify.trials import ACTUATOR, BODY, IdentifyLimits, Trial, find_trials
from profiler.log import LogContents

__all__ = ["Identification", "depth_noise_m", "identify", "piston_noise_mm"]


@dataclass(frozen=True)
class Identification:
    """Everything `profiler identify` found and fitted."""

    logs: list[str]
    actuator: ModelFit | None
    body: ModelFit | None
    piston_noise_mm: float | None
    depth_noise_m: float | None
    sample_rate_hz: float | None
    left_out: list[Problem]       # trials not used, with the reason
    notes: list[Problem]          # trials cut, and other remarks
    base: FloatConfig             # the configuration the experiments ran with (first log's)
    trial_counts: dict[str, int] = field(default_factory=dict)   # found, per experiment
    actuator_depth_span_m: float = 0.0


def identify(logs: list[tuple[LogContents, FloatConfig]], limits: IdentifyLimits = IdentifyLimits(),
             output: str = "position") -> Identification:
    """Find, screen and fit the trials of all the logs (each with its embedded float
    configuration). Fits the experiments that have usable trials; the others are None."""
    usable: dict[str, list[Trial]] = {ACTUATOR: [], BODY: []}
    counts = {ACTUATOR: 0, BODY: 0}
    left_out: list[Problem] = []
    notes: list[Problem] = []
    for contents, _config in logs:
        found = find_trials(contents)
        left_out.extend(found.left_out)
        notes.extend(found.notes)
        for tr in found.trials:
            counts[tr.experiment] += 1
            kept, why = screen(tr, limits)
            if kept is None:
                left_out.append(Problem(f"{tr.name} at t = {tr.t_s[0]:.2f} s: left out: {why}", tr.log))
                continue
            if why:
                notes.append(Problem(f"{tr.name}: {why}", tr.log))
            usable[tr.experiment].append(kept)
    base = logs[0][1] if logs else FloatConfig()
    actuator = fit_model(ACTUATOR, usable[ACTUATOR], output) if usable[ACTUATOR] else None
    body = fit_model(BODY, usable[BODY], output) if usable[BODY] else None
    all_trials = usable[ACTUATOR] + usable[BODY]
    rate = 1.0 / float(np.median([t.period_s for t in all_trials])) if all_trials else None
    return Identification(
        [c.path for c, _ in logs], actuator, body,
        piston_noise_mm(all_trials),
        depth_noise_m(usable[BODY], base.sensors.depth_resolution_m) if usable[BODY] else None,
        rate, left_out, notes, base, counts, depth_span_m(usable[ACTUATOR]))


def piston_noise_mm(trials: list[Trial]) -> float | None:
    """Standard deviation of the piston reading's noise, mm, from second differences
    (white noise of variance s² gives second differences of variance 6 s²; the piston's own
    acceleration is far below that at 50 Hz)."""
    return _noise([t.piston_mm for t in trials], 0.0)


def depth_noise_m(trials: list[Trial], resolution_m: float) -> float | None:
    """Standard deviation of the depth reading's noise, m, as piston_noise_mm, less the
    quantisation's share (resolution² / 12)."""
    return _noise([t.depth_m for t in trials], resolution_m ** 2 / 12.0)


def _noise(series: list[np.ndarray], quantisation_var: float) -> float | None:
    d2 = [np.diff(y, 2) for y in series if len(y) > 3]
    d2 = [d[np.isfinite(d)] for d in d2]
    allv = np.concatenate(d2) if d2 else np.array([])
    if len(allv) < 10:
        return None
    var = float(np.mean(allv ** 2)) / 6.0 - quantisation_var
    return math.sqrt(max(var, 0.0))

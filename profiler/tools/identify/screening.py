"""Screening the trials: which can be fitted, and where a trial is cut (the surface, the
bottom). A trial too poor to fit is left out with the reason (IdentifyLimits)."""
from __future__ import annotations

import math

import numpy as np

from profiler.tools.identify.trials import ACTUATOR, IdentifyLimits, Trial

__all__ = ["screen"]


def screen(trial: Trial, limits: IdentifyLimits) -> tuple[Trial | None, str | None]:
    """(the trial, possibly cut, or None; why it was cut or left out, or None)."""
    dt = np.diff(trial.t_s)
    h = float(np.median(dt))
    if not h > 0 or np.max(np.abs(dt - h)) > limits.uneven_time_fraction * h:
        return None, f"the samples are not evenly spaced (period {h:g} s, intervals {dt.min():g} to {dt.max():g} s)"
    if trial.experiment == ACTUATOR:
        return _screen_actuator(trial, limits, h)
    return _screen_body(trial, limits, h)


def _missing(values: np.ndarray) -> float:
    return float(np.mean(~np.isfinite(values)))


def _screen_actuator(trial: Trial, limits: IdentifyLimits, h: float) -> tuple[Trial | None, str | None]:
    missing = _missing(trial.piston_mm)
    if missing > limits.max_missing_fraction:
        return None, f"{100 * missing:.0f} % of the piston readings are missing"
    # The last tick's command belongs to what follows the trial (it acts after the last sample).
    on = np.nonzero(trial.voltage_v[:-1] != 0.0)[0]
    if not len(on):
        return None, "the voltage was never on"
    duration = (on[-1] - on[0] + 1) * h
    if duration < limits.min_step_s:
        return None, f"too short: the voltage was on for {duration:.2f} s (at least {limits.min_step_s:g} s)"
    x = trial.piston_mm
    ok = np.isfinite(x)
    first = _mean_around(x, ok, on[0], -1, round(0.5 / h))
    last = _mean_around(x, ok, on[-1] + 1, +1, round(0.5 / h))
    travel = abs(last - first)
    if not travel >= limits.min_travel_mm:
        return None, (f"too short: the piston travelled {travel:.2f} mm (at least "
                      f"{limits.min_travel_mm:g} mm)")
    mean_speed = travel / duration
    window_s = limits.stall_travel_mm / mean_speed
    window = max(3, round(window_s / h))
    if len(on) >= 2 * window:
        k = np.arange(len(trial.t_s))
        seg = on[-window:]
        sel = seg[ok[seg]]
        end_speed = abs(np.polyfit(k[sel] * h, x[sel], 1)[0]) if len(sel) > 2 else 0.0
        if end_speed < limits.stall_fraction * mean_speed:
            return None, (f"saturated: the piston stopped with the voltage on (at {x[sel].mean():+.1f} mm: "
                          f"{end_speed:.2f} mm/s over the last {window_s:.2g} s against "
                          f"{mean_speed:.2f} mm/s on average): an end stop or a stall")
    return trial, None


def _mean_around(x: np.ndarray, ok: np.ndarray, at: int, direction: int, n: int) -> float:
    idx = np.arange(at - n, at) if direction < 0 else np.arange(at, at + n)
    idx = idx[(idx >= 0) & (idx < len(x))]
    idx = idx[ok[idx]]
    return float(np.mean(x[idx])) if len(idx) else math.nan


def _screen_body(trial: Trial, limits: IdentifyLimits, h: float) -> tuple[Trial | None, str | None]:
    for name, values in (("depth", trial.depth_m), ("piston", trial.piston_mm)):
        missing = _missing(values)
        if missing > limits.max_missing_fraction:
            return None, f"{100 * missing:.0f} % of the {name} readings are missing"
    z = trial.depth_m
    step_k = _step_index(trial)
    note = None
    end = len(z)
    shallow = np.nonzero(np.isfinite(z) & (z < limits.surface_contact_m))[0]
    if len(shallow):
        end = int(shallow[0])
        note = f"cut at t = {trial.t_s[end]:.2f} s: at the surface (depth under {limits.surface_contact_m:g} m)"
    # The bottom (or anything that holds the float): it stops moving while it should not.
    window = max(3, round(limits.bottom_window_s / h))
    zz = np.where(np.isfinite(z), z, np.nan)
    for k in range(step_k + window, end - window, max(1, window // 2)):
        seg = zz[k:k + window]
        seg = seg[np.isfinite(seg)]
        if len(seg) > 2 and abs(seg[-1] - seg[0]) < limits.bottom_speed_m_s * window * h:
            moved = abs(np.nanmean(zz[k:k + window]) - np.nanmean(zz[step_k:step_k + window]))
            if moved > limits.min_depth_change_m:
                end = k
                note = f"cut at t = {trial.t_s[k]:.2f} s: the float stopped moving (the bottom?)"
                break
    free_s = (end - step_k) * h
    if free_s < limits.min_free_s:
        why = note + ", leaving" if note else "too short:"
        return None, (f"{why} {free_s:.1f} s of free motion after the step (at least "
                      f"{limits.min_free_s:g} s)")
    seg = z[step_k:end]
    seg = seg[np.isfinite(seg)]
    if len(seg) < 2 or abs(seg[-1] - seg[0]) < limits.min_depth_change_m:
        moved = abs(seg[-1] - seg[0]) if len(seg) >= 2 else 0.0
        return None, (f"the float moved {moved:.3f} m after the step (at least "
                      f"{limits.min_depth_change_m:g} m)")
    return (trial.cut(end) if end < len(z) else trial), note


def _step_index(trial: Trial) -> int:
    """The first sample after the piston step of a body trial: where the piston has moved
    half way to its new position (the whole trial when that is not seen)."""
    x = trial.piston_mm
    p = trial.params
    if "from_mm" in p and "to_mm" in p and p["to_mm"] != p["from_mm"]:
        half = 0.5 * (p["from_mm"] + p["to_mm"])
        past = (x - half) * math.copysign(1.0, p["to_mm"] - p["from_mm"]) > 0
        idx = np.nonzero(past & np.isfinite(x))[0]
        if len(idx):
            return int(idx[0])
    return 0

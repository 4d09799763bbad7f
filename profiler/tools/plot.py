"""Figures of a run log (`profiler plot`); needs matplotlib (`pip install 'profiler[plot]'`).

One page of panels over a shared time axis: depth (measured, estimated, true in simulation,
the target with its settling band, the reference the controller tracks), piston (measured,
estimated, reference, true), motor voltage, and the integrator (the neutral-position
estimate, beside the true neutral position in simulation). The mission's states are shaded
spans named on the top panel; aborts are red lines. Figures are `matplotlib.figure.Figure`
objects, not pyplot: no global state, no GUI backend, Agg renders them to a file.
"""
from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.transforms import blended_transform_factory

from common.errors import InputError, Problem
from profiler.brain.config import FloatConfig
from profiler.log import FLOAT_STATE, MISSION_EVENT, SIM_TRUTH, LogContents
from profiler.tools.report import require_topics

__all__ = ["PANELS", "figure", "save"]

PANELS = ("depth", "piston", "voltage", "integrator")
_HEIGHTS = {"depth": 3.0, "piston": 2.0, "voltage": 1.4, "integrator": 1.4}
_STATE_COLOURS = {"idle": "#dddddd", "dive": "#9ecae1", "hold": "#a1d99b", "profile": "#bcbddc",
                  "surface": "#fdd0a2", "abort": "#fc9272", "done": "#eeeeee", "aborted": "#eeeeee"}
_MEASURED = dict(color="0.55", lw=0.5, alpha=0.8)
_TRUE = dict(color="black", lw=1.0)


def _column(messages: Sequence[dict], key: str) -> np.ndarray:
    """One field as floats; null (a missing reading, no target) is NaN, a gap in a line."""
    return np.array([m.get(key) for m in messages], dtype=float)


class _Data:
    """The log's topics as arrays, cut to [start_s, end_s]."""

    def __init__(self, contents: LogContents, start_s: float | None, end_s: float | None):
        def window(messages: list[dict]) -> list[dict]:
            lo = -np.inf if start_s is None else start_s
            hi = np.inf if end_s is None else end_s
            return [m for m in messages if lo <= m["t_s"] <= hi]

        self.states = window(contents.topic(FLOAT_STATE))
        if not self.states:
            raise InputError(Problem(f"no /float/state messages between {start_s} s and {end_s} s",
                                     contents.path))
        self.truth = window(contents.topic(SIM_TRUTH))
        self.events = window(contents.topic(MISSION_EVENT))
        self.t_s = _column(self.states, "t_s")
        self.period_s = float(np.median(np.diff(self.t_s[:1000]))) if len(self.t_s) > 1 else 0.0
        self.truth_t_s = _column(self.truth, "t_s")

    def state(self, key: str) -> np.ndarray:
        return _column(self.states, key)

    def true(self, key: str) -> np.ndarray:
        return _column(self.truth, key)


def _depth(ax, d: _Data, band_fraction: float) -> None:
    target = d.state("target_depth_m")
    ax.fill_between(d.t_s, target * (1 - band_fraction), target * (1 + band_fraction),
                    color="tab:red", alpha=0.15, lw=0, label=f"target ±{100 * band_fraction:g} %")
    ax.plot(d.t_s, d.state("depth_m"), label="measured", **_MEASURED)
    ax.plot(d.t_s, d.state("reference_depth_m"), color="tab:red", lw=0.8, ls=":", label="reference")
    ax.plot(d.t_s, target, color="tab:red", lw=1.0, ls="--", label="target")
    ax.plot(d.t_s, d.state("depth_est_m"), color="tab:blue", lw=1.0, label="estimated")
    if d.truth:
        ax.plot(d.truth_t_s, d.true("depth_m"), label="true", **_TRUE)
    ax.invert_yaxis()  # depth is positive down: the float goes down the page
    ax.set_ylabel("depth, m")


def _piston(ax, d: _Data, config: FloatConfig) -> None:
    ax.plot(d.t_s, d.state("piston_mm"), label="measured", **_MEASURED)
    ax.plot(d.t_s, d.state("piston_ref_mm"), color="tab:red", lw=0.8, ls="--", label="reference")
    ax.plot(d.t_s, d.state("piston_est_mm"), color="tab:blue", lw=1.0, label="estimated")
    if d.truth:
        ax.plot(d.truth_t_s, d.true("piston_mm"), label="true", **_TRUE)
    lo, hi = config.actuator.travel_mm
    ax.set_ylim(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
    ax.set_ylabel("piston, mm\n(+ out: rises)")


def _voltage(ax, d: _Data, config: FloatConfig) -> None:
    volts = d.state("voltage_v")
    ax.plot(d.t_s, volts, color="#c8b6e2", lw=0.5, label="commanded")
    # Sensor noise through the inner loop's gain hides the trend: show a 1 s mean over it.
    n = max(1, int(round(1.0 / d.period_s))) if d.period_s > 0 else 1
    if len(volts) > n:
        valid = np.isfinite(volts)
        kernel = np.ones(n)
        total = np.convolve(np.where(valid, volts, 0.0), kernel, mode="same")
        count = np.convolve(valid.astype(float), kernel, mode="same")  # fewer at the ends
        mean = np.divide(total, count, out=np.full_like(total, np.nan), where=count > 0)
        ax.plot(d.t_s, mean, color="tab:purple", lw=1.0, label="1 s mean")
    u = config.actuator.max_voltage_v
    for limit in (-u, u):
        ax.axhline(limit, color="0.6", lw=0.6, ls=":")
    ax.set_ylim(-1.15 * u, 1.15 * u)
    ax.set_ylabel("motor, V")


def _integrator(ax, d: _Data) -> None:
    ax.plot(d.t_s, d.state("integrator_mm"), color="tab:green", lw=1.0, label="integrator")
    if d.truth:
        ax.plot(d.truth_t_s, d.true("neutral_piston_mm"), label="true neutral", **_TRUE)
    ax.set_ylabel("neutral est., mm")


def _state_spans(axes, d: _Data, label_ax) -> None:
    """Shade each run of one state (and segment) and name it on `label_ax`."""
    names = [(m["state"], m["segment"]) for m in d.states]
    t = d.t_s
    period = d.period_s
    total = max(t[-1] - t[0], period, 1e-9)
    starts = [0] + [i for i in range(1, len(names)) if names[i] != names[i - 1]]
    text_at = blended_transform_factory(label_ax.transData, label_ax.transAxes)
    for k, i in enumerate(starts):
        j = starts[k + 1] if k + 1 < len(starts) else len(names)
        state, segment = names[i]
        t0, t1 = t[i], t[j - 1] + period
        for ax in axes:
            ax.axvspan(t0, t1, color=_STATE_COLOURS.get(state, "#f0f0f0"), alpha=0.45, lw=0, zorder=0)
        width = (t1 - t0) / total
        if width < 0.012:
            continue  # too narrow to name; the colour still shows it
        name = state if segment is None or state in ("done", "aborted") else f"{state} {segment}"
        label_ax.text((t0 + t1) / 2, 0.98, name, transform=text_at, ha="center", va="top",
                      fontsize=7, rotation=0 if width > 0.06 else 90, clip_on=True, color="0.25")


def _events(axes, d: _Data) -> None:
    for e in d.events:
        if e["kind"] in ("start", "segment_done"):
            continue  # the state spans show these
        colour = "tab:red" if e["kind"] == "abort" else "0.3"
        for ax in axes:
            ax.axvline(e["t_s"], color=colour, lw=1.0, ls="-" if e["kind"] == "abort" else "--")


def _title(contents: LogContents, d: _Data) -> str:
    run = contents.metadata.get("run", {})
    parts = [run.get("mission") or Path(contents.path).stem]
    if run.get("controller"):
        parts.append(f"controller {run['controller']}")
    parts.append(f"simulated, seed {run.get('seed', '?')}" if d.truth else "on the float")
    if run.get("command") == "replay":
        parts.append("replay")
    final = d.states[-1]["state"]
    parts.append({"done": "completed", "aborted": "aborted and surfaced"}.get(final, f"ends in {final}"))
    if contents.truncated:
        parts.append("TRUNCATED")
    return ", ".join(parts)


def figure(contents: LogContents, config: FloatConfig | None = None,
           panels: Sequence[str] = PANELS, start_s: float | None = None,
           end_s: float | None = None, width_in: float = 12.0) -> Figure:
    """One page with `panels` (names from PANELS) stacked over a shared time axis."""
    require_topics(contents, FLOAT_STATE)
    unknown = [p for p in panels if p not in PANELS]
    if unknown or not panels:
        raise ValueError(f"panels must be among {PANELS}, got {list(panels)}")
    config = config or FloatConfig()
    d = _Data(contents, start_s, end_s)
    heights = [_HEIGHTS[p] for p in panels]
    fig = Figure(figsize=(width_in, 0.9 + 1.25 * sum(heights)), layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True, gridspec_kw={"height_ratios": heights})
    axes = list(np.atleast_1d(axes))
    for name, ax in zip(panels, axes):
        if name == "depth":
            _depth(ax, d, config.settle.band_fraction)
        elif name == "piston":
            _piston(ax, d, config)
        elif name == "voltage":
            _voltage(ax, d, config)
        else:
            _integrator(ax, d)
        ax.grid(True, lw=0.3, alpha=0.6)
        # outside, on the right: inside it would hide data and the state names
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7, frameon=False)
        ax.set_label(name)  # so callers and tests can find a panel by name
    _state_spans(axes, d, axes[0])
    _events(axes, d)
    axes[-1].set_xlabel("time since the first sample, s")
    axes[-1].set_xlim(d.t_s[0], d.t_s[-1])
    fig.suptitle(_title(contents, d), fontsize=10)
    return fig


def save(contents: LogContents, path: str | os.PathLike[str], config: FloatConfig | None = None,
         split: bool = False, start_s: float | None = None, end_s: float | None = None,
         dpi: int = 110) -> list[Path]:
    """Write the page to `path` (format from its suffix), or with `split` one file per panel
    (`FIG-depth.png`, ...); returns the files written."""
    path = Path(path)
    jobs = ([(path.with_name(f"{path.stem}-{p}{path.suffix}"), (p,)) for p in PANELS]
            if split else [(path, PANELS)])
    written = []
    for out, panels in jobs:
        fig = figure(contents, config, panels, start_s, end_s)
        try:
            fig.savefig(out, dpi=dpi)
        except (OSError, ValueError) as e:
            # ValueError: a suffix matplotlib cannot write
            raise InputError(Problem(f"cannot write the figure: {e}", str(out))) from None
        written.append(out)
    return written

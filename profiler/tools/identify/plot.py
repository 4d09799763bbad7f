"""Figures of an identification (`profiler identify --plot`), like the paper's Figures 7 and 8;
needs matplotlib (`pip install 'profiler[plot]'`).

One figure per experiment, one column of two panels per trial: above, the velocity (the
measured one by centred differences as the paper shows it, light; its 0.2 s running mean,
darker; the true one in simulation, black; the model's, blue); below, the measured position
(piston or depth) and the model's, which is what was fitted. Figures are
`matplotlib.figure.Figure` objects, not pyplot: no global state, Agg renders them.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from profiler.tools.identify import ACTUATOR, Identification, ModelFit

__all__ = ["figure", "save"]

_COLUMNS = 4
_MEAN_S = 0.2


def _running_mean(t_s: np.ndarray, y: np.ndarray) -> np.ndarray:
    h = float(np.median(np.diff(t_s))) if len(t_s) > 1 else 1.0
    n = max(1, int(round(_MEAN_S / h)))
    ok = np.isfinite(y)
    num = np.convolve(np.where(ok, y, 0.0), np.ones(n), mode="same")
    den = np.convolve(ok.astype(float), np.ones(n), mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, np.nan)


def figure(fit: ModelFit) -> Figure:
    """The figure of one experiment's fit."""
    actuator = fit.experiment == ACTUATOR
    trials = fit.trials
    cols = min(_COLUMNS, len(trials))
    rows = math.ceil(len(trials) / cols)
    fig = Figure(figsize=(4.0 * cols, 4.4 * rows), layout="constrained")
    grid = fig.add_gridspec(2 * rows, cols)
    v_unit, y_unit = ("mm/s", "mm") if actuator else ("m/s", "m")
    y_name = "piston" if actuator else "depth"
    if actuator:
        title = (f"Experiment 1 (eq. 9): K_x = {fit.gain.value:.4g} mm/s/V +-{fit.gain.ci95_max:.2g}, "
                 f"tau_x = {fit.time_constant.value:.3g} s +-{fit.time_constant.ci95_max:.2g}")
        if fit.pressure is not None:
            title += f", K_z = {fit.pressure.value:.3g} mm/s/m +-{fit.pressure.ci95_max:.2g}"
    else:
        assert fit.neutral is not None
        title = (f"Experiment 2 (eq. 10): K_b = {fit.gain.value:.4g} m/s/mm +-{fit.gain.ci95_max:.2g}, "
                 f"tau_b = {fit.time_constant.value:.3g} s +-{fit.time_constant.ci95_max:.2g}, "
                 f"x_n = {fit.neutral.value:+.2f} mm +-{fit.neutral.ci95_max:.2g}")
    title += f" (95 %); fitted on the {fit.output}, fit {fit.fit_pct:.1f} % on the {y_name}"
    fig.suptitle(title, fontsize=10)
    for i, tr in enumerate(trials):
        r, c = divmod(i, cols)
        top = fig.add_subplot(grid[2 * r, c])
        bottom = fig.add_subplot(grid[2 * r + 1, c], sharex=top)
        t = tr.t_s - tr.t_s[0]
        top.plot(t, tr.velocity, color="0.8", lw=0.5, label="measured (centred differences)")
        top.plot(t, _running_mean(tr.t_s, tr.velocity), color="0.45", lw=0.8, label=f"its {_MEAN_S:g} s mean")
        if tr.true_velocity is not None:
            top.plot(t, tr.true_velocity, color="black", lw=0.8, label="true")
        top.plot(t, tr.predicted_velocity, color="tab:blue", lw=1.2, label="model")
        truth = f", {tr.fit_true_velocity_pct:.1f} % true" if tr.fit_true_velocity_pct is not None else ""
        top.set_title(f"{tr.name}\nvelocity fit {tr.fit_velocity_pct:.1f} %{truth}", fontsize=8)
        # the noise of a centred difference is large: scale to the model and the truth
        ref = np.concatenate([tr.predicted_velocity[np.isfinite(tr.predicted_velocity)],
                              tr.true_velocity[np.isfinite(tr.true_velocity)] if tr.true_velocity is not None
                              else np.array([])])
        if len(ref):
            lo, hi = float(ref.min()), float(ref.max())
            pad = 0.3 * max(hi - lo, 1e-9)
            top.set_ylim(lo - pad, hi + pad)
        top.set_ylabel(f"velocity, {v_unit}", fontsize=8)
        bottom.plot(t, tr.output, ".", color="0.55", ms=1.0, label="measured")
        bottom.plot(t, tr.predicted, color="tab:blue", lw=1.2, label="model")
        bottom.set_ylabel(f"{y_name}, {y_unit}", fontsize=8)
        bottom.set_xlabel("time in the trial, s", fontsize=8)
        bottom.set_title(f"{y_name} fit {tr.fit_pct:.2f} %", fontsize=8)
        if not actuator:
            bottom.invert_yaxis()  # depth drawn downwards
        for ax in (top, bottom):
            ax.tick_params(labelsize=7)
            ax.grid(True, lw=0.3, alpha=0.5)
        if i == 0:
            top.legend(fontsize=6, loc="best")
            bottom.legend(fontsize=6, loc="best")
    return fig


def save(ident: Identification, out: str | Path) -> list[Path]:
    """One file per identified experiment: OUT-actuator.png, OUT-body.png (format from the
    suffix, png by default)."""
    out = Path(out)
    suffix = out.suffix or ".png"
    written = []
    for name, fit in (("actuator", ident.actuator), ("body", ident.body)):
        if fit is None:
            continue
        path = out.with_name(f"{out.stem}-{name}{suffix}")
        fig = figure(fit)
        fig.savefig(path, dpi=90 if len(fit.trials) <= 8 else 60)   # many trials: a big page
        written.append(path)
    return written

"""What `profiler identify` writes: the model file, the JSON numbers, the cautions and the
printed summary, from an Identification."""
from __future__ import annotations

from profiler.tools.identify.fit import ACTUATOR_TAU_BOUNDS_S, BODY_TAU_BOUNDS_S, PRESSURE_MIN_DEPTH_SPAN_M
from profiler.tools.identify.identification import Identification
from profiler.tools.identify.models import Estimate, ModelFit
from profiler.tools.identify.trials import ACTUATOR, BODY

__all__ = ["as_dict", "cautions", "model_yaml", "summary"]


def _g(value: float, digits: int = 4) -> str:
    return f"{value:.{digits}g}"


def _pm(e: Estimate) -> str:
    return f"+-{e.ci95_max:.2g} ({100 * e.relative_ci95:.2g} %)"


def model_yaml(ident: Identification, command: str = "profiler identify") -> str:
    """MODEL.yaml: a plant file (`profiler simulate --plant`) that is also a float
    configuration (`--config`): only the keys both accept. What was not identified comes from
    the configuration the experiments ran with, and says so."""
    base = ident.base
    act, body = ident.actuator, ident.body
    lines = ["# The float's model, identified by profiler identify (§3.2: first-order models fitted",
             "# by output error) from:"]
    lines += [f"#   {p}" for p in ident.logs]
    lines += [f"# with: {command}",
              "# +-: 95 % intervals, the larger of the white-residual and the trial-clustered one",
              "# (profiler/tools/identify/fit.py).",
              "model: identified", "actuator:"]
    lo, hi = base.actuator.travel_mm
    if act is not None:
        lines += [f"  gain_mm_per_s_per_v: {_g(act.gain.value, 5)}   # K_x {_pm(act.gain)}; "
                  f"{len(act.trials)} trials, fit {act.fit_pct:.2f} % on the {act.output}",
                  f"  time_constant_s: {_g(act.time_constant.value, 4)}   # tau_x {_pm(act.time_constant)}"]
        if act.pressure is not None:
            lines += [f"  # pressure load (eq. 7): {act.pressure.value:+.4g} mm/s per m of depth "
                      f"+-{act.pressure.ci95_max:.2g}, fitted but not part of this model;",
                      "  # the gain is the speed per volt at the surface"]
    else:
        lines += ["  # K_x, tau_x not identified (no usable actuator_step trials): the experiments' configuration",
                  f"  gain_mm_per_s_per_v: {base.actuator.gain_mm_per_s_per_v!r}",
                  f"  time_constant_s: {base.actuator.time_constant_s!r}"]
    lines += [f"  max_voltage_v: {float(base.actuator.max_voltage_v)!r}   # not identified: "
              "the experiments' configuration",
              f"  travel_mm: [{float(lo)!r}, {float(hi)!r}]   # idem",
              "body:"]
    if body is not None:
        assert body.neutral is not None
        lines += [f"  gain_m_per_s_per_mm: {_g(body.gain.value, 5)}   # K_b {_pm(body.gain)}; "
                  f"{len(body.trials)} trials, fit {body.fit_pct:.2f} % on the "
                  f"{'depth' if body.output == 'position' else 'velocity'}",
                  f"  time_constant_s: {_g(body.time_constant.value, 4)}   # tau_b {_pm(body.time_constant)}",
                  f"neutral_offset_mm: {body.neutral.value:.4f}   # x_n +-{body.neutral.ci95_max:.2g}, taken "
                  "constant over the trials' depths"]
    else:
        lines += ["  # K_b, tau_b not identified (no usable piston_step trials): the experiments' configuration",
                  f"  gain_m_per_s_per_mm: {base.body.gain_m_per_s_per_mm!r}",
                  f"  time_constant_s: {base.body.time_constant_s!r}",
                  f"neutral_offset_mm: {float(base.neutral_offset_mm)!r}   # not identified"]
    lines += [f"neutral_drift_mm_per_m: {float(base.neutral_drift_mm_per_m)!r}   # not identified: "
              "the experiments' configuration (profiler calibrate at several depths measures it)"]
    s = base.sensors
    rate = ident.sample_rate_hz or s.rate_hz
    pn, dn = ident.piston_noise_mm, ident.depth_noise_m
    lines += ["sensors:",
              f"  rate_hz: {float(round(rate, 6))!r}   # the logs' sample rate",
              f"  depth_noise_m: {_g(dn, 3)}   # from the depth's second differences" if dn is not None
              else f"  depth_noise_m: {float(s.depth_noise_m)!r}   # not measured: the experiments' configuration",
              f"  depth_resolution_m: {float(s.depth_resolution_m)!r}   # not identified: "
              "the experiments' configuration",
              f"  piston_noise_mm: {_g(pn, 3)}   # from the piston's second differences" if pn is not None
              else f"  piston_noise_mm: {float(s.piston_noise_mm)!r}   # not measured: the experiments' configuration"]
    return "\n".join(lines) + "\n"


def _estimate_dict(e: Estimate | None) -> dict | None:
    return None if e is None else {"value": e.value, "ci95": e.ci95, "ci95_robust": e.ci95_robust,
                                   "ci95_max": e.ci95_max}


def as_dict(ident: Identification) -> dict:
    """JSON-ready numbers (benchmarks, `profiler identify --json`)."""
    def model(m: ModelFit | None) -> dict | None:
        if m is None:
            return None
        return {"output": m.output, "gain": _estimate_dict(m.gain),
                "time_constant_s": _estimate_dict(m.time_constant),
                "neutral_mm": _estimate_dict(m.neutral),
                "pressure_mm_s_per_m": _estimate_dict(m.pressure),
                "fit_pct": m.fit_pct, "fit_velocity_pct": m.fit_velocity_pct,
                "fit_true_velocity_pct": m.fit_true_velocity_pct,
                "residual_rms": m.residual_rms, "residual_lag1": m.residual_lag1,
                "samples": m.samples, "parameters": m.parameters,
                "trials": [{"trial": t.name, "log": t.log, "samples": t.samples, "fit_pct": t.fit_pct,
                            "fit_velocity_pct": t.fit_velocity_pct,
                            "fit_true_velocity_pct": t.fit_true_velocity_pct} for t in m.trials]}
    return {"logs": ident.logs, "actuator": model(ident.actuator), "body": model(ident.body),
            "piston_noise_mm": ident.piston_noise_mm, "depth_noise_m": ident.depth_noise_m,
            "sample_rate_hz": ident.sample_rate_hz, "trials_found": ident.trial_counts,
            "left_out": [str(p) for p in ident.left_out], "notes": [str(p) for p in ident.notes]}


def cautions(ident: Identification) -> list[str]:
    """What a user should know before trusting the model, in words (none: nothing to say)."""
    out = []
    for name, fit, kind in (("actuator", ident.actuator, "actuator_step"), ("body", ident.body, "piston_step")):
        experiment = ACTUATOR if name == "actuator" else BODY
        if fit is None:
            found = ident.trial_counts.get(experiment, 0)
            what = f"all {found} {kind} trials were left out" if found else f"no {kind} trials"
            out.append(f"the {name} is not identified ({what}): a model file keeps the "
                       f"experiments' configuration for it")
            continue
        for label, e in (("gain", fit.gain), ("time constant", fit.time_constant)):
            if e.relative_ci95 > 0.2:
                out.append(f"the {name}'s {label} is poorly determined (+-{100 * e.relative_ci95:.0f} % "
                           f"at 95 %): more, longer or larger trials, or the model does not fit")
        if fit.fit_pct < 90.0:
            out.append(f"the {name}'s first-order model fits poorly ({fit.fit_pct:.1f} %): the "
                       f"float may not be first order, or the trials are disturbed")
        bound = ACTUATOR_TAU_BOUNDS_S if experiment == ACTUATOR else BODY_TAU_BOUNDS_S
        if not 1.01 * bound[0] < fit.time_constant.value < 0.99 * bound[1]:
            out.append(f"the {name}'s time constant {fit.time_constant.value:.3g} s is at the end of the "
                       f"range searched {bound}: not identifiable from these trials")
    act = ident.actuator
    if act is not None and act.pressure is None:
        out.append(f"the actuator trials' depths span {ident.actuator_depth_span_m:.2f} m (under "
                   f"{PRESSURE_MIN_DEPTH_SPAN_M:g} m): the pressure load (eq. 7) is not fitted")
    return out


def summary(ident: Identification) -> str:
    """The report `profiler identify` prints."""
    out: list[str] = []
    for m in (ident.actuator, ident.body):
        if m is not None:
            out += _model_lines(m)
    noise = _noise_line(ident)
    if noise:
        out.append(noise)
    return "\n".join(out)


def _row(name: str, e: Estimate, unit: str, paper: str, digits: int = 4) -> str:
    rel = f" ({100 * e.relative_ci95:.2g} %)" if name in ("K_x", "tau_x", "K_b", "tau_b") else ""
    return (f"  {name:<6} = {e.value:.{digits}g} {unit:<11} +-{e.ci95_max:.2g}{rel}   [white residuals "
            f"+-{e.ci95:.2g}, clustered by trial +-{e.ci95_robust:.2g}]   paper {paper}")


def _model_lines(m: ModelFit) -> list[str]:
    """One fitted model in the report: its equation, parameters, fit and trials."""
    actuator = m.experiment == ACTUATOR
    title = ("actuator, eq. 9: X(s)s = K_x / (tau_x s + 1) U(s)" if actuator and m.pressure is None else
             "actuator, eq. 7: X(s)s = (K_x U(s) - K_z Z(s)) / (tau_x s + 1)" if actuator else
             "body, eq. 10: Z(s)s = -K_b / (tau_b s + 1) (X(s) - x_n)")
    out = [f"{title}, fitted on the {m.output}: {len(m.trials)} trials, {m.samples} samples; "
           "+-: 95 %"]
    if actuator:
        out.append(_row("K_x", m.gain, "mm/s per V", "0.444", 5))
        out.append(_row("tau_x", m.time_constant, "s", "0.09"))
        if m.pressure is not None:
            out.append(_row("K_z", m.pressure, "mm/s per m", "(neglected)", 3))
    else:
        out.append(_row("K_b", m.gain, "m/s per mm", "0.0156"))
        out.append(_row("tau_b", m.time_constant, "s", "10.1"))
        assert m.neutral is not None
        out.append(_row("x_n", m.neutral, "mm", "0 (assumed)", 3))
    true = m.fit_true_velocity_pct
    where = "piston position" if actuator else "depth"
    unit = ("mm" if actuator else "m") + ("/s" if m.output == "velocity" else "")
    out.append(f"  fit {m.fit_pct:.2f} % on the {where}, {m.fit_velocity_pct:.1f} % on the velocity "
               "by centred differences"
               + (f", {true:.2f} % on the true velocity" if true is not None else "")
               + f"; residual RMS {m.residual_rms:.3g} {unit}, lag-1 autocorrelation {m.residual_lag1:.2f}")
    width = max(len(t.name) for t in m.trials)
    out.append(f"  {'trial':<{width}} {'fit':>8} {'fit v':>7}" + (f" {'fit v true':>10}" if true is not None else ""))
    for t in m.trials:
        tv = f" {t.fit_true_velocity_pct:8.2f} %" if t.fit_true_velocity_pct is not None else ""
        out.append(f"  {t.name:<{width}} {t.fit_pct:6.2f} % {t.fit_velocity_pct:5.1f} %{tv}")
    return out


def _noise_line(ident: Identification) -> str:
    """The sensors' noise in the report ("" when neither was measured)."""
    parts = []
    if ident.piston_noise_mm is not None:
        parts.append(f"piston {ident.piston_noise_mm:.3f} mm")
    if ident.depth_noise_m is not None:
        parts.append(f"depth {1e3 * ident.depth_noise_m:.2f} mm (beside the "
                     f"{1e3 * ident.base.sensors.depth_resolution_m:g} mm resolution)")
    if not parts:
        return ""
    return "sensor noise (standard deviation, from second differences): " + ", ".join(parts)

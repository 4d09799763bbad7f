"""Neutral-buoyancy calibration against the simulator's truth (docs/design.md#targets: within
0.1 mm of the truth after at most 120 s of hold; the drift within 0.05 mm/m from two depths).

Every run is the composition `profiler calibrate` makes (profiler.cli.compose's brain and
simulator, the calibration mission, profiler.tools.calibration.Calibrator, runner.fly), without
writing a log.
The float configuration is the default one: the brain believes x_n = 0 and no drift, and is
never told the plant's offset or drift.

1. One depth (2 m in the 5 m pool): for each plant model (identified, physical) and seed, a
   neutral offset drawn in ±5 mm and a drift in ±0.5 mm/m (seeded), default sensor noise.
   Ours: the error of the calibration file's neutral_piston_mm against the truth x_n(2 m),
   its stated uncertainty, the hold time it took to converge. The same instant: the default
   controller's own neutral estimate (the depth filter's state, Tick.integrator_mm). The
   paper's PI (Table 1) flying the same dive and a 300 s hold: its integrator after the same
   time from the start, after 120 s and after 300 s of hold; and our estimator run passively
   on the PI's hold.
2. Two depths (1 m and 4 m): the fitted drift against the truth.
3. The paper's Figure 11 trial: at rest at 3.7 m, target 1.5 m held 300 s, the plant's
   neutral 4 mm from where the uncalibrated brain believes it (the integrator "started far
   from neutral"), with the PI and with the default controller, uncalibrated and calibrated
   (the file part 2's routine wrote for that plant): overshoot, 5 % settling, final error.

    python benchmarks/calibration.py [--seeds N]   # writes benchmarks/results/calibration.json and .md
    python benchmarks/calibration.py --table       # the .md again from the .json
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from profiler.tools.calibration import CalibrationFile, Calibrator, calibration_mission_text, window_mean
from profiler.cli import compose
from profiler.brain.config import FloatConfig
from profiler.flight.metrics import step_metrics
from profiler.log.sink import NullSink
from profiler.brain.mission import parse_mission
from profiler.flight.runner import fly
from common.yamlfile import parse
from sim.plant import PlantConfig, PlantState, make_plant
from stamp import document, read_results, stamp, write_table

PLANTS = ("identified", "physical")
DEPTH_M = 2.0
DRIFT_DEPTHS_M = (1.0, 4.0)
PI_DURATION_S = 420.0


class Passive:
    """A brain stand-in for a Calibrator that only watches: the hold goes on."""

    def request_abort(self, reason: str) -> None: ...
    def request_segment_done(self, reason: str) -> None: ...


def plant_config(model: str, offset_mm: float, drift_mm_per_m: float, **extra) -> PlantConfig:
    return PlantConfig.model_validate({"model": model, "neutral_offset_mm": offset_mm,
                                       "neutral_drift_mm_per_m": drift_mm_per_m, **extra})


def true_neutral_mm(plant: PlantConfig, depth_m: float) -> float:
    """The plant's x_n at depth_m (no leak), mm."""
    state = PlantState(0.0, 0.0, 0.0, 0.0, depth_m, 0.0, ("free", "free"))
    return make_plant(plant).neutral_piston_mm(state)


def calibrate(plant: PlantConfig, depths_m: tuple[float, ...], seed: int) -> dict:
    """The calibrate routine; returns its points, file, failure and the ticks it saw."""
    config = FloatConfig()
    mission = parse_mission(parse(calibration_mission_text(depths_m, config.calibrate)), config)
    brain = compose.build_brain(mission, config)
    cal = Calibrator(brain.config, depths_m, brain.executive)
    truth_t, truth_n = [], []
    wall0 = time.perf_counter()
    with compose.sim_hal(plant, seed) as hal:
        def on_tick(tick):
            cal.on_tick(tick)
            truth = hal.truth()
            truth_t.append(tick.t_s)
            truth_n.append(truth.neutral_piston_mm)
        outcome = fly(hal, brain, NullSink(), on_tick=on_tick)
    wall = time.perf_counter() - wall0
    file = cal.result() if cal.converged and outcome.completed else None
    return {"cal": cal, "file": file, "outcome": outcome, "wall_s": wall,
            "truth_t": np.array(truth_t), "truth_n": np.array(truth_n)}


def paper_pi_hold(plant: PlantConfig, seed: int, duration_s: float = PI_DURATION_S) -> dict:
    """The paper's PI: from the surface, the reference at DEPTH_M for duration_s (the paper's
    way: no settling test, the PI on the physical plant does not pass one within 600 s);
    its integrator over time, and our estimator run passively on the same flight (it may
    drop any part of the descent, and is given the whole flight to converge)."""
    config = FloatConfig()
    text = (f"name: pi-hold\ncontroller: pi\nsegments:\n"
            f"  - hold: {{depth_m: {DEPTH_M}, duration_s: {duration_s}}}\n")
    mission = parse_mission(parse(text), config)
    brain = compose.build_brain(mission, config)
    watch = config.model_copy(update={"calibrate": config.calibrate.model_copy(
        update={"hold_lost_s": 1e9, "hold_timeout_s": duration_s})})
    watcher = Calibrator(watch, (DEPTH_M,), Passive(), hold_segments=(0,))
    rows = []
    with compose.sim_hal(plant, seed) as hal:
        def on_tick(tick):
            watcher.on_tick(tick)
            rows.append((tick.t_s, tick.integrator_mm))
        fly(hal, brain, NullSink(), on_tick=on_tick)
    a = np.array(rows)
    return {"t_s": a[:, 0], "integrator_mm": a[:, 1], "watcher": watcher}


def at_time(t_s: np.ndarray, values: np.ndarray, when_s: float) -> float:
    k = min(int(np.searchsorted(t_s, when_s - 1e-9)), len(t_s) - 1)
    return float(values[k])


def one_depth(model: str, seed: int, rng: np.random.Generator) -> dict:
    offset, drift = float(rng.uniform(-5, 5)), float(rng.uniform(-0.5, 0.5))
    plant = plant_config(model, offset, drift)
    truth = true_neutral_mm(plant, DEPTH_M)
    run = calibrate(plant, (DEPTH_M,), seed)
    row = {"model": model, "seed": seed, "offset_mm": round(offset, 4), "drift_mm_per_m": round(drift, 4),
           "true_neutral_mm": round(truth, 4), "wall_s": round(run["wall_s"], 2)}
    cal, file = run["cal"], run["file"]
    if file is None:
        row["failure"] = cal.failure or run["outcome"].reason
        return row
    r = cal.results[0]
    e = r.estimate
    conv_t = e.end_s
    row |= {"ours_mm": round(file.neutral_piston_mm, 4),
            "ours_error_mm": round(file.neutral_piston_mm - truth, 4),
            "ours_window_truth_error_mm": round(e.neutral_mm - window_mean(run["truth_t"], run["truth_n"],
                                                                           e.start_s, e.end_s), 4),
            "ours_uncertainty_mm": round(file.uncertainty_mm, 4),
            "ours_hold_s": round(r.hold_s, 2), "ours_total_s": round(conv_t, 2),
            "filter_error_mm": round(r.controller_neutral_mm - truth, 4)}
    pi = paper_pi_hold(plant, seed)
    t, integ = pi["t_s"], pi["integrator_mm"]
    row |= {"pi_same_time_error_mm": round(at_time(t, integ, conv_t) - truth, 4),
            "pi_180s_error_mm": round(at_time(t, integ, 180.0) - truth, 4),
            "pi_end_error_mm": round(float(integ[-1]) - truth, 4)}
    w = pi["watcher"]
    if w.results:
        we = w.results[0].estimate
        row |= {"ours_on_pi_error_mm": round(we.neutral_mm - true_neutral_mm(plant, we.depth_m), 4),
                "ours_on_pi_s": round(w.results[0].hold_s, 2)}
    return row


def two_depths(model: str, seed: int, rng: np.random.Generator) -> dict:
    offset, drift = float(rng.uniform(-5, 5)), float(rng.uniform(-0.5, 0.5))
    plant = plant_config(model, offset, drift)
    z0, z1 = DRIFT_DEPTHS_M
    true_slope = (true_neutral_mm(plant, z1) - true_neutral_mm(plant, z0)) / (z1 - z0)
    run = calibrate(plant, DRIFT_DEPTHS_M, seed)
    row = {"model": model, "seed": seed, "offset_mm": round(offset, 4), "drift_mm_per_m": round(drift, 4),
           "true_slope_mm_per_m": round(true_slope, 4), "wall_s": round(run["wall_s"], 2)}
    file = run["file"]
    if file is None:
        row["failure"] = run["cal"].failure or run["outcome"].reason
        return row
    row |= {"slope_mm_per_m": round(file.neutral_drift_mm_per_m, 4),
            "slope_error_mm_per_m": round(file.neutral_drift_mm_per_m - true_slope, 4),
            "neutral_error_mm": round(file.neutral_piston_mm - true_neutral_mm(plant, file.depth_m), 4),
            "uncertainty_mm": round(file.uncertainty_mm, 4),
            "hold_s": [round(r.hold_s, 2) for r in run["cal"].results],
            "total_s": round(run["outcome"].duration_s, 2), "file": file.model_dump(mode="json")}
    return row


#: the Figure 11 trial's seeds (seed 0 is the table of the trial; docs/calibrate.md)
FIGURE_11_SEEDS = 4


def figure_11(model: str, seed: int, calibration: CalibrationFile | None, controller: str,
              plant: PlantConfig) -> dict:
    """At rest at 3.7 m, hold 1.5 m for 300 s: overshoot, settling, final error on the truth."""
    config = FloatConfig()
    ctl = f"controller: {controller}\n" if controller != "tracking" else ""
    text = f"name: fig11\n{ctl}limits: {{max_depth_m: 4.9}}\nsegments:\n  - hold: {{depth_m: 1.5, duration_s: 300}}\n"
    mission = parse_mission(parse(text), config)
    brain = compose.build_brain(mission, config, calibration)
    start = plant.initial.depth_m
    rows = []
    with compose.sim_hal(plant, seed) as hal:
        def on_tick(tick):
            tr = hal.truth()
            rows.append((tick.t_s, tr.depth_m, tick.integrator_mm, tr.neutral_piston_mm))
        outcome = fly(hal, brain, NullSink(), on_tick=on_tick)
    a = np.array(rows)
    m = step_metrics(a[:, 0], a[:, 1], start, 1.5)
    return {"model": model, "controller": controller, "calibrated": calibration is not None,
            "completed": outcome.completed,
            "overshoot_pct": round(m.overshoot_pct, 2), "settling_s": round(m.settling_s, 2),
            "final_error_mm": round(1000 * m.final_error_m, 2),
            # what the controller starts from at the target: the PI's integrator has no drift term
            "start_neutral_error_mm": round(brain.config.neutral_offset_mm
                                            + (brain.config.neutral_drift_mm_per_m * 1.5
                                               if controller == "tracking" else 0.0)
                                            - true_neutral_mm(plant, 1.5), 3),
            "final_integrator_error_mm": round(a[-1, 2] - a[-1, 3], 3)}


def summary(values: list[float]) -> dict:
    v = np.abs(np.array(values, float))
    if v.size == 0:
        return {}
    return {"max_abs": round(float(v.max()), 4), "rms": round(float(np.sqrt(np.mean(v ** 2))), 4),
            "median_abs": round(float(np.median(v)), 4)}


def _log(label: str, model: str, row: dict, skip: tuple[str, ...]) -> None:
    print(f"{label} {model:10s}" + (f" seed {row['seed']}" if "seed" in row else "") + ": "
          + ", ".join(f"{k} {v}" for k, v in row.items() if k not in skip), file=sys.stderr)


def run_model(out: dict, mi: int, model: str, seeds: int) -> None:
    """One plant model's rows: one depth and two depths per seed, then the Figure 11 trial."""
    rng = np.random.default_rng(2023 + mi)
    for seed in range(seeds):
        row = one_depth(model, seed, rng)
        out["one_depth"].append(row)
        _log("1 depth ", model, row, ("model", "seed"))
    rng = np.random.default_rng(4046 + mi)
    for seed in range(seeds):
        row = two_depths(model, seed, rng)
        out["two_depths"].append(row)
        _log("2 depths", model, row, ("model", "seed", "file"))
    # Figure 11: offset -4 mm, drift +0.3 mm/m, at rest at 3.7 m (piston at x_n(3.7 m))
    plant0 = plant_config(model, -4.0, 0.3)
    x_start = true_neutral_mm(plant0, 3.7)
    plant = plant_config(model, -4.0, 0.3, initial={"depth_m": 3.7, "piston_mm": x_start})
    fit = calibrate(plant_config(model, -4.0, 0.3), DRIFT_DEPTHS_M, 0)["file"]
    for controller in ("pi", "tracking"):
        for cal in (None, fit):
            row = figure_11(model, 0, cal, controller, plant)
            out["figure_11"].append(row)
            _log("fig 11  ", model, row, ("model",))
            # one trial is one sample of the sensors' noise: the same trial on more seeds
            for seed in range(1, FIGURE_11_SEEDS):
                out["figure_11_seeds"].append({**figure_11(model, seed, cal, controller, plant), "seed": seed})


def one_depth_summary(rows: list[dict]) -> dict:
    """One model's one-depth rows: converged, errors against the truth, hold times, the PI's."""
    ok = [r for r in rows if "failure" not in r]
    return {
        "runs": len(rows), "converged": len(ok),
        "ours_error_mm": summary([r["ours_error_mm"] for r in ok]),
        "ours_within_2_uncertainties": sum(abs(r["ours_error_mm"]) <= 2 * r["ours_uncertainty_mm"] for r in ok),
        "ours_uncertainty_mm_max": round(max(r["ours_uncertainty_mm"] for r in ok), 4) if ok else None,
        "ours_hold_s": {"median": round(float(np.median([r["ours_hold_s"] for r in ok])), 1),
                        "max": round(max(r["ours_hold_s"] for r in ok), 1)} if ok else {},
        "filter_error_mm": summary([r["filter_error_mm"] for r in ok]),
        "pi_same_time_error_mm": summary([r["pi_same_time_error_mm"] for r in ok]),
        "pi_180s_error_mm": summary([r["pi_180s_error_mm"] for r in ok]),
        "pi_end_error_mm": summary([r["pi_end_error_mm"] for r in ok]),
        "ours_on_pi_error_mm": summary([r["ours_on_pi_error_mm"] for r in ok if "ours_on_pi_error_mm" in r]),
        "ours_on_pi_converged": sum("ours_on_pi_error_mm" in r for r in ok),
        "ours_on_pi_s_median": round(float(np.median([r["ours_on_pi_s"] for r in ok if "ours_on_pi_s" in r]
                                                     or [math.nan])), 1),
    }


def two_depths_summary(rows: list[dict], model: str) -> dict:
    two = [r for r in rows if r["model"] == model and "failure" not in r]
    return {"runs": sum(r["model"] == model for r in rows), "converged": len(two),
            "slope_error_mm_per_m": summary([r["slope_error_mm_per_m"] for r in two]),
            "neutral_error_mm": summary([r["neutral_error_mm"] for r in two])}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="seeds per plant model (default 10)")
    ap.add_argument("--table", action="store_true", help="only write the .md again from the .json (runs nothing)")
    args = ap.parse_args(argv)
    path = Path(__file__).parent / "results" / "calibration.json"
    if args.table:
        print(write_table(path, markdown(read_results(path))))
        return 0
    t0 = time.perf_counter()
    out: dict = {"command": "python benchmarks/calibration.py" + (f" --seeds {args.seeds}" if args.seeds != 10 else ""),
                 **stamp(),
                 "config": "default float configuration (believes x_n = 0, no drift); default sensor noise",
                 "draws": "neutral_offset_mm ~ U(-5, 5), neutral_drift_mm_per_m ~ U(-0.5, 0.5), numpy "
                          "default_rng(2023 + model index)", "one_depth": [], "two_depths": [],
                 "figure_11": [], "figure_11_seeds": []}
    for mi, model in enumerate(PLANTS):
        run_model(out, mi, model, args.seeds)
    sm: dict = {}
    for model in PLANTS:
        sm[model] = one_depth_summary([r for r in out["one_depth"] if r["model"] == model])
        sm[model]["two_depths"] = two_depths_summary(out["two_depths"], model)
    out["summary"] = sm
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(write_table(path, markdown(out)).read_text(encoding="utf-8"))
    print(f"written to {path} in {out['wall_s']:.0f} s", file=sys.stderr)
    return 0


def _one_depth_table(sm: dict) -> str:
    lines = ["| plant | runs | ours: max / RMS error | within 2 u | hold to converge: median / max | "
             "depth filter then: max / RMS | paper's PI integrator at the same time: max / RMS | "
             "PI at 180 s | PI at 420 s |",
             "|---|---|---|---|---|---|---|---|---|"]
    for model, s in sm.items():
        e, f, p1, p2, p3 = (s["ours_error_mm"], s["filter_error_mm"], s["pi_same_time_error_mm"],
                            s["pi_180s_error_mm"], s["pi_end_error_mm"])
        lines.append(f"| {model} | {s['converged']}/{s['runs']} | {e['max_abs']:.3f} / {e['rms']:.3f} mm | "
                     f"{s['ours_within_2_uncertainties']}/{s['converged']} | {s['ours_hold_s']['median']:.0f} / "
                     f"{s['ours_hold_s']['max']:.0f} s | {f['max_abs']:.3f} / {f['rms']:.3f} mm | "
                     f"{p1['max_abs']:.2f} / {p1['rms']:.2f} mm | {p2['max_abs']:.3f} / {p2['rms']:.3f} mm | "
                     f"{p3['max_abs']:.3f} / {p3['rms']:.3f} mm |")
    return "\n".join(lines)


def _two_depths_table(sm: dict) -> str:
    lines = ["| plant | runs | drift error: max / RMS | neutral at 1 m: max / RMS |", "|---|---|---|---|"]
    for model, m in sm.items():
        s = m["two_depths"]
        lines.append(f"| {model} | {s['converged']}/{s['runs']} | {s['slope_error_mm_per_m']['max_abs']:.4f} / "
                     f"{s['slope_error_mm_per_m']['rms']:.4f} mm/m | {s['neutral_error_mm']['max_abs']:.3f} / "
                     f"{s['neutral_error_mm']['rms']:.3f} mm |")
    return "\n".join(lines)


def _figure_11_table(rows: list[dict]) -> str:
    lines = ["| plant | controller | start | believed x_n(1.5 m) - truth at start | overshoot | 5 % settling | "
             "error after 300 s | integrator - truth after 300 s |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['model']} | {r['controller']} | {'calibrated' if r['calibrated'] else 'uncalibrated'} | "
                     f"{r['start_neutral_error_mm']:+.2f} mm | {r['overshoot_pct']:.1f} % | {r['settling_s']:.1f} s | "
                     f"{r['final_error_mm']:+.1f} mm | {r['final_integrator_error_mm']:+.3f} mm |")
    return "\n".join(lines)


def _figure_11_seeds_table(out: dict) -> str:
    lines = ["| plant | controller | start | overshoot: median / worst | 5 % settling: median / worst |",
             "|---|---|---|---|---|"]
    for r0 in out["figure_11"]:
        key = (r0["model"], r0["controller"], r0["calibrated"])
        same = [r0] + [r for r in out.get("figure_11_seeds", [])
                       if (r["model"], r["controller"], r["calibrated"]) == key]
        o = [r["overshoot_pct"] for r in same]
        t = [r["settling_s"] for r in same]
        lines.append(f"| {r0['model']} | {r0['controller']} | {'calibrated' if r0['calibrated'] else 'uncalibrated'} | "
                     f"{np.median(o):.1f} / {max(o):.1f} % | {np.median(t):.1f} / {max(t):.1f} s |")
    return "\n".join(lines)


def markdown(out: dict) -> str:
    """benchmarks/results/calibration.md (docs/calibrate.md's tables), from the results alone."""
    sm = out["summary"]
    return document("Neutral-buoyancy calibration against the simulator's truth", out,
                    f"{out['config']}; {out['draws']}. One depth (2 m):", _one_depth_table(sm),
                    "Two depths (1 m and 4 m), the fitted drift against the truth:", _two_depths_table(sm),
                    "The paper's Figure 11 trial (at rest at 3.7 m, the target 1.5 m held 300 s):",
                    _figure_11_table(out["figure_11"]),
                    f"The same trial over seeds 0-{max((r['seed'] for r in out.get('figure_11_seeds', [])), default=0)}"
                    " (the sensors' noise):",
                    _figure_11_seeds_table(out))

if __name__ == "__main__":
    sys.exit(main())

"""Model identification from the experiment missions (§3.2), through the whole
pipeline: `profiler simulate` flies missions/experiment-actuator.yaml and
missions/experiment-body.yaml on a simulated plant with the default sensor noise, then
profiler.tools.identify (what `profiler identify` runs) fits eq. 9 (with eq. 7's pressure term) and
eq. 10 to the logs. The brain is never told the plant: it believes the paper's float.

- the paper's identified plant, seed 0, and the spread over seeds 0..N-1 beside the intervals;
- plants with other parameters;
- the physical plant (eq. 3, 4), fitted on the position and, as the paper did, on the velocity;
- the paper's PI step (0.5 m -> 1.5 m) flown on the physical plant and on the model
  identified from it: how well the identified model predicts the float.

Writes benchmarks/results/identify.json and .md (docs/identify.md's tables).

    python benchmarks/identify.py [--seeds N]
    python benchmarks/identify.py --table      # the .md again from the .json
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from profiler.tools import identify as ident
from profiler.cli import main as profiler
from profiler.log import read_log
from profiler.flight.metrics import step_metrics
from profiler.tools.report import embedded_config
from stamp import document, read_results, stamp, write_table

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = [ROOT / "missions" / "experiment-actuator.yaml", ROOT / "missions" / "experiment-body.yaml"]
PAPER = {"K_x": 0.444, "tau_x": 0.09, "K_b": 0.0156, "tau_b": 10.1, "x_n": 0.0}
PLANTS = {   # name: (plant file text, the truth)
    "identified (the paper's eq. 9, 10)": ("", PAPER | {"K_z": 0.0}),
    "faster actuator, lighter body, x_n -2 mm": (
        "actuator: {gain_mm_per_s_per_v: 0.55, time_constant_s: 0.13}\n"
        "body: {gain_m_per_s_per_mm: 0.019, time_constant_s: 7.5}\nneutral_offset_mm: -2.0\n",
        {"K_x": 0.55, "tau_x": 0.13, "K_z": 0.0, "K_b": 0.019, "tau_b": 7.5, "x_n": -2.0}),
    "quicker actuator, heavier body, x_n +1.5 mm": (
        "actuator: {gain_mm_per_s_per_v: 0.50, time_constant_s: 0.07}\n"
        "body: {gain_m_per_s_per_mm: 0.0135, time_constant_s: 12.0}\nneutral_offset_mm: 1.5\n",
        {"K_x": 0.50, "tau_x": 0.07, "K_z": 0.0, "K_b": 0.0135, "tau_b": 12.0, "x_n": 1.5}),
    "slower actuator, x_n +1 mm": (
        "actuator: {gain_mm_per_s_per_v: 0.36, time_constant_s: 0.06}\n"
        "body: {gain_m_per_s_per_mm: 0.017, time_constant_s: 9.0}\nneutral_offset_mm: 1.0\n",
        {"K_x": 0.36, "tau_x": 0.06, "K_z": 0.0, "K_b": 0.017, "tau_b": 9.0, "x_n": 1.0}),
}
PHYSICAL = "model: physical\n"


def fly(workdir: Path, tag: str, plant_text: str, seed: int) -> tuple[list[Path], list[int]]:
    plant = workdir / f"{tag}-plant.yaml"
    plant.write_text(plant_text or "# the paper's identified float\n")
    logs, statuses = [], []
    for mission in MISSIONS:
        log = workdir / f"{tag}-{mission.stem}-seed{seed}.mcap"
        statuses.append(profiler(["simulate", str(mission), "--plant", str(plant), "--seed", str(seed),
                                  "--log", str(log), "--quiet"]))
        logs.append(log)
    return logs, statuses


def identify(logs: list[Path], output: str = "position") -> ident.Identification:
    pairs = []
    for p in logs:
        contents = read_log(p)
        pairs.append((contents, embedded_config(contents)[0]))
    return ident.identify(pairs, output=output)


def numbers(r: ident.Identification) -> dict:
    out: dict = {}
    for key, e in (("K_x", r.actuator and r.actuator.gain), ("tau_x", r.actuator and r.actuator.time_constant),
                   ("K_z", r.actuator and r.actuator.pressure), ("K_b", r.body and r.body.gain),
                   ("tau_b", r.body and r.body.time_constant), ("x_n", r.body and r.body.neutral)):
        if e:
            out[key] = {"value": e.value, "ci95": e.ci95_max, "ci95_white": e.ci95, "ci95_clustered": e.ci95_robust}
    for key, m in (("actuator", r.actuator), ("body", r.body)):
        if m is not None:
            out[f"{key}_fit_pct"] = round(m.fit_pct, 3)
            out[f"{key}_fit_velocity_pct"] = round(m.fit_velocity_pct, 2)
            if m.fit_true_velocity_pct is not None:
                out[f"{key}_fit_true_velocity_pct"] = round(m.fit_true_velocity_pct, 3)
            out[f"{key}_trials"] = len(m.trials)
    out["piston_noise_mm"] = r.piston_noise_mm
    out["depth_noise_m"] = r.depth_noise_m
    out["left_out"] = [str(p) for p in r.left_out]
    return out


def errors(found: dict, truth: dict) -> dict:
    out = {}
    for key, true in truth.items():
        if key in found:
            v = found[key]["value"]
            out[key] = (100 * (v - true) / true) if key not in ("x_n", "K_z") else v - true
    return out


def step(workdir: Path, tag: str, plant_text: str, config_text: str) -> dict:
    """The paper's PI, 0.5 m -> 1.5 m from rest, no noise: overshoot and settling on the truth."""
    data = yaml.safe_load(plant_text) or {}
    data["sensors"] = {"depth_noise_m": 0.0, "depth_resolution_m": 0.0, "piston_noise_mm": 0.0}
    data["initial"] = {"depth_m": 0.5, "piston_mm": 0.0}
    plant = workdir / f"{tag}-step-plant.yaml"
    plant.write_text(yaml.safe_dump(data))
    config = workdir / f"{tag}-step-config.yaml"
    config.write_text(config_text)
    mission = workdir / "step.yaml"
    mission.write_text("name: step\ncontroller: pi\nsegments:\n  - hold: {depth_m: 1.5, duration_s: 300}\n")
    log = workdir / f"{tag}-step.mcap"
    status = profiler(["simulate", str(mission), "--plant", str(plant), "--config", str(config),
                       "--log", str(log), "--quiet"])
    truth = read_log(log).topic("/sim/truth")
    t = np.array([m["t_s"] for m in truth])
    z = np.array([m["depth_m"] for m in truth])
    m = step_metrics(t, z, 0.5, 1.5)
    return {"status": status, "overshoot_pct": round(m.overshoot_pct, 1), "settling_s": round(m.settling_s, 1)}


def identified_plants(work: Path, seeds: int, out: dict) -> None:
    """Each plant of PLANTS, seed 0; on the first, the velocity fit and the spread over seeds."""
    for i, (name, (text, truth)) in enumerate(PLANTS.items()):
        logs, statuses = fly(work, f"p{i}", text, 0)
        t0 = time.perf_counter()
        r = identify(logs)
        found = numbers(r)
        out["plants"][name] = {"plant": text, "truth": truth, "mission_exit": statuses,
                               "identified": found, "error_pct_or_abs": errors(found, truth),
                               "fit_s": round(time.perf_counter() - t0, 2)}
        if i == 0:
            paper_way = numbers(identify(logs, "velocity"))
            out["identified_plant_velocity_output"] = {"identified": paper_way,
                                                       "error_pct_or_abs": errors(paper_way, truth)}
            out["seeds"] = seed_spread(work, f"p{i}", text, found, seeds)


def seed_spread(work: Path, tag: str, text: str, found: dict, seeds: int) -> dict:
    """Each parameter over seeds 0..seeds-1 (seed 0's `found`): mean, spread, mean interval."""
    spread: dict[str, list[float]] = {}
    cis: dict[str, list[float]] = {}
    for seed in range(1, seeds):
        more, _ = fly(work, tag, text, seed)
        for key, v in numbers(identify(more)).items():
            if isinstance(v, dict):
                spread.setdefault(key, [found[key]["value"]]).append(v["value"])
                cis.setdefault(key, [found[key]["ci95"]]).append(v["ci95"])
    return {key: {"values": vals, "mean": float(np.mean(vals)),
                  "std": float(np.std(vals, ddof=1)) if len(vals) > 1 else None,
                  "mean_ci95": float(np.mean(cis[key])),
                  "mean_ci95_over_1.96_std":
                      float(np.mean(cis[key]) / (1.96 * np.std(vals, ddof=1)))
                      if len(vals) > 2 else None}
            for key, vals in spread.items()}


def physical_plant(work: Path) -> dict:
    """The physical plant: fitted on the position and the velocity, the body per step size, and
    the paper's PI step on it, on the model identified from it and on eq. 9, 10."""
    logs, statuses = fly(work, "phys", PHYSICAL, 0)
    phys = {"mission_exit": statuses, "position": numbers(identify(logs)),
            "velocity": numbers(identify(logs, "velocity"))}
    phys["body_by_step_size"] = body_by_step_size(logs)
    model = work / "physical-identified.yaml"
    model.write_text(ident.model_yaml(identify(logs)))
    phys["model_yaml"] = model.read_text()
    phys["pi_step_0.5_to_1.5_m"] = {
        "physical plant": step(work, "s-phys", PHYSICAL, ""),
        "model identified from it": step(work, "s-model", model.read_text(), ""),
        "the paper's eq. 9, 10": step(work, "s-paper", "", "")}
    return phys


def body_by_step_size(logs: list[Path]) -> dict:
    """The linearisation depends on the speed (eq. 8): the body fitted to each step size alone."""
    pairs = [(c, embedded_config(c)[0]) for c in (read_log(p) for p in logs)]
    body_trials = [t for t in ident.find_trials(pairs[1][0]).trials]
    by_step = {}
    for size in (9, 13, 17, 21):
        chosen = [ident.screen(t, ident.IdentifyLimits())[0] for t in body_trials
                  if abs(abs(t.params.get("step_mm", 0.0)) - size) < 1e-9]
        m = ident.fit_model(ident.BODY, [t for t in chosen if t is not None])
        by_step[f"{size} mm"] = {"K_b": m.gain.value, "tau_b": m.time_constant.value,
                                 "fit_pct": round(m.fit_pct, 2),
                                 "terminal_speed_m_s": m.gain.value * size}
    return by_step


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="seeds on the identified plant (default 5)")
    parser.add_argument("--table", action="store_true", help="only write the .md again from the .json (runs nothing)")
    args = parser.parse_args(argv)
    path = ROOT / "benchmarks" / "results" / "identify.json"
    if args.table:
        print(write_table(path, markdown(read_results(path))))
        return 0
    out: dict = {"command": "python benchmarks/identify.py" + (f" --seeds {args.seeds}" if args.seeds != 5 else ""),
                 **stamp(), "missions": [str(m.relative_to(ROOT)) for m in MISSIONS], "plants": {}}
    wall0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        identified_plants(work, args.seeds, out)
        out["physical"] = physical_plant(work)
    out["wall_s"] = round(time.perf_counter() - wall0, 1)
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(write_table(path, markdown(out)).read_text(encoding="utf-8"))
    print(f"written to {path} in {out['wall_s']} s", file=sys.stderr)
    return 0


#: (key, significant digits, the column's title): docs/identify.md's columns, then K_z
COLUMNS = (("K_x", 4, "K_x mm/s/V"), ("tau_x", 3, "tau_x s"), ("K_b", 4, "K_b m/s/mm"), ("tau_b", 4, "tau_b s"),
           ("x_n", 2, "x_n mm"))
K_Z = ("K_z", 2, "K_z mm/s per m")


def _sig(x: float, digits: int) -> str:
    """x to `digits` significant digits, without an exponent (0.000054, not 5.4e-05)."""
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    return f"{x:.{max(0, digits - 1 - math.floor(math.log10(abs(x))))}f}"


def _cell(d: dict, key: str, digits: int, err: dict | None = None) -> str:
    """value ± its 95 % interval, and the relative error against the truth if given."""
    if key not in d:
        return "-"
    text = f"{_sig(d[key]['value'], digits)} ± {_sig(d[key]['ci95'], 2)}"
    if err is not None and key in err and key not in ("x_n", "K_z"):
        text += f" ({err[key]:+.2f} %)"
    return text


def _plants_table(out: dict) -> str:
    lines = ["| plant | " + " | ".join(title for _, _, title in COLUMNS) + " | fit x / z |",
             "|---|" + "---|" * (len(COLUMNS) + 1)]
    for i, (name, p) in enumerate(out["plants"].items()):
        found = p["identified"]
        lines.append(f"| {name}: truth | " + " | ".join(f"{p['truth'].get(k, 0):g}" for k, _, _ in COLUMNS) + " | |")
        lines.append("| identified | " + " | ".join(_cell(found, k, d, p["error_pct_or_abs"]) for k, d, _ in COLUMNS)
                     + f" | {found.get('actuator_fit_pct', '-')} % / {found.get('body_fit_pct', '-')} % |")
        if i == 0 and "identified_plant_velocity_output" in out:
            v = out["identified_plant_velocity_output"]["identified"]
            lines.append("| the same, fitted on the velocity (`--output velocity`, the paper's way) | "
                         + " | ".join(_cell(v, k, d) for k, d, _ in COLUMNS) + " | |")
    return "\n".join(lines)


def _physical_table(phys: dict) -> str:
    columns = (*COLUMNS[:2], K_Z, *COLUMNS[2:])
    lines = ["| physical plant (`model: physical`) | " + " | ".join(title for _, _, title in columns)
             + " | fit x / z |", "|---|" + "---|" * (len(columns) + 1)]
    for label in ("position", "velocity"):
        f = phys[label]
        lines.append(f"| fitted on the {label} | " + " | ".join(_cell(f, k, d) for k, d, _ in columns)
                     + f" | {f.get('actuator_fit_pct', '-')} % / {f.get('body_fit_pct', '-')} % |")
    return "\n".join(lines)


def _seed_lines(seeds: dict) -> str:
    lines = ["Seeds on the identified plant: mean, standard deviation, mean 95 % interval:", ""]
    for key, s in seeds.items():
        if s["std"] is None:
            lines.append(f"- {key}: {s['mean']}")
            continue
        ratio = s["mean_ci95_over_1.96_std"]
        lines.append(f"- {key}: {s['mean']:.5g}, sd {s['std']:.2g}, ci95 {s['mean_ci95']:.2g}"
                     + ("" if ratio is None else f" (ci95 / 1.96 sd = {ratio:.2f})"))
    return "\n".join(lines)


def markdown(out: dict) -> str:
    """benchmarks/results/identify.md (docs/identify.md's tables), from the results alone."""
    phys = out["physical"]
    by_step = "; ".join(f"{k}: K_b {v['K_b']:.4g}, tau_b {v['tau_b']:.3g} s"
                        for k, v in phys["body_by_step_size"].items())
    pi = "; ".join(f"{k}: {v['overshoot_pct']} %, {v['settling_s']} s"
                   for k, v in phys["pi_step_0.5_to_1.5_m"].items())
    return document("Model identification through the whole pipeline", out,
                    "Both ready missions flown on each plant with the default noise (seed 0), the brain "
                    "believing the paper's float; ± is the quoted 95 % interval, then the error against the truth.",
                    _plants_table(out), _physical_table(phys),
                    "Physical plant, the body fitted to each step size alone (the rising and the sinking trial): "
                    + by_step + ".", _seed_lines(out.get("seeds", {})),
                    "The paper's PI, 0.5 m -> 1.5 m: " + pi + ".")

if __name__ == "__main__":
    sys.exit(main())

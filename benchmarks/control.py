"""Depth control against the physical limit: ours against the paper's PI and PID, same runs.

Cases (docs/design.md#targets), all with the default sensor noise and measured on the
simulator's truth:
- depth steps of 0.5, 1, 2 and 10 m from rest (the 10 m one in 30 m of water): settling time
  (last time outside ±5 % of the target) divided by the minimum rest-to-rest time on that
  plant (an LP over the plant's own linear model, profiler.brain.trajectory.fastest with the full
  voltage and travel), overshoot, final error;
- the 1 m step on plants with ±30 % error in each gain and time constant (one at a time, and
  the two worst combinations), on the physical plant (eq. 3-4), and with neutral offsets of
  ±3 mm the controller is not told;
- holding a depth for 10 minutes: true RMS depth error and true piston travel per minute, on
  the identified and the physical plant.

    python benchmarks/control.py            # writes benchmarks/results/control.json and .md
    python benchmarks/control.py --table    # the .md again from the .json

The brain always believes the paper's float (the default configuration).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from common.model_params import ActuatorParams, BodyParams
from profiler.cli import compose
from profiler.brain.config import FloatConfig
from profiler.flight.metrics import step_metrics
from profiler.brain.mission import parse_mission
from profiler.flight import runner
from profiler.log.sink import NullSink
from profiler.brain.model import LinearModel
from profiler.brain.trajectory import PlanLimits, fastest
from common.yamlfile import parse
from sim import PlantConfig
from stamp import document, read_results, stamp, write_table

CONTROLLERS = ("pi", "pid", "tracking")
NOMINAL = {"actuator": {"gain_mm_per_s_per_v": 0.444, "time_constant_s": 0.09},
           "body": {"gain_m_per_s_per_mm": 0.0156, "time_constant_s": 10.1}}


def fly(plant: PlantConfig, mission_text: str, seed: int = 0, config: FloatConfig | None = None
        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Fly a mission with the brain of `config` (default: the default float); truth time,
    depth and piston, and each tick's segment (-1 outside one)."""
    config = config or FloatConfig()
    brain = compose.build_brain(parse_mission(parse(mission_text), config), config)
    t, z, x, seg = [], [], [], []
    with compose.sim_hal(plant, seed) as hal:
        def record(tick) -> None:
            truth = hal.truth()
            t.append(truth.t_s)
            z.append(truth.depth_m)
            x.append(truth.piston_mm)
            seg.append(-1 if tick.segment is None else tick.segment)
        runner.fly(hal, brain, NullSink(), on_tick=record)
    return np.array(t), np.array(z), np.array(x), np.array(seg)


def bound_s(plant: PlantConfig, start_m: float, target_m: float) -> float:
    """Minimum rest-to-rest time on the plant's linear model (docs/design.md#measuring-a-step)."""
    if plant.model == "identified":
        act, body = plant.actuator, plant.body
    else:  # the physical plant's identified equivalent (eq. 9, 10 by construction)
        act, body = ActuatorParams(max_voltage_v=plant.actuator.max_voltage_v,
                                   travel_mm=plant.actuator.travel_mm), BodyParams()
    x_n = plant.neutral_offset_mm
    model = LinearModel(act, body, x_n, plant.neutral_drift_mm_per_m)
    dt = 0.05 if abs(target_m - start_m) <= 2 else 0.1
    plan = fastest(model, (0.0, model.neutral_at(start_m), 0.0, start_m), target_m,
                   PlanLimits(act.max_voltage_v, act.travel_mm, no_overshoot=False), dt_s=dt)
    return plan.duration_s if plan else math.nan


def step_case(controller: str, plant_keys: dict, start_m: float, target_m: float) -> dict:
    x_n = plant_keys.get("neutral_offset_mm", 0.0)
    plant = PlantConfig.model_validate({**plant_keys, "initial": {"depth_m": start_m, "piston_mm": x_n},
                                        "water": {"bottom_m": max(5.0, 3 * target_m)}})
    bound = bound_s(plant, start_m, target_m)
    hold = round(6 * bound + 200)
    mission = (f"name: step\ncontroller: {controller}\nlimits: {{max_depth_m: {3 * target_m}, "
               f"max_duration_s: {hold + 10}}}\nsegments:\n"
               f"  - hold: {{depth_m: {target_m}, duration_s: {hold}}}\n")
    if controller == "tracking":
        mission = mission.replace("controller: tracking\n", "")
    t, z, _, _ = fly(plant, mission)
    m = step_metrics(t, z, start_m, target_m)
    # "Settled" only if the last 20 % of the run stays in the band.
    tail = z[int(0.8 * len(z)):]
    settled = bool(np.all(np.abs(tail - target_m) <= 0.05 * target_m))
    return {"controller": controller, "start_m": start_m, "target_m": target_m,
            "bound_s": round(bound, 2), "settling_s": round(m.settling_s, 2) if settled else None,
            "ratio": round(m.settling_s / bound, 3) if settled else None,
            "overshoot_pct": round(m.overshoot_pct, 2),
            "final_error_mm": round(1000 * float(np.mean(tail - target_m)), 2)}


def hold_case(controller: str, plant_keys: dict, depth_m: float = 2.0, duration_s: float = 600.0,
              settle_s: float = 120.0) -> dict:
    plant = PlantConfig.model_validate({**plant_keys, "initial": {"depth_m": depth_m}})
    mission = (f"name: hold\n{'' if controller == 'tracking' else f'controller: {controller}'}\n"
               f"segments:\n  - hold: {{depth_m: {depth_m}, duration_s: {duration_s + settle_s}}}\n")
    t, z, x, _ = fly(plant, mission)
    k = t >= settle_s
    rms = float(np.sqrt(np.mean((z[k] - depth_m) ** 2)))
    travel = float(np.sum(np.abs(np.diff(x[k]))) / (duration_s / 60))
    return {"controller": controller, "plant": plant_keys.get("model", "identified"),
            "rms_mm": round(1000 * rms, 2), "travel_mm_per_min": round(travel, 2)}


def variants() -> list[tuple[str, dict]]:
    out = [("nominal", {})]
    for group, key in (("actuator", "gain_mm_per_s_per_v"), ("actuator", "time_constant_s"),
                       ("body", "gain_m_per_s_per_mm"), ("body", "time_constant_s")):
        for f in (0.7, 1.3):
            keys = json.loads(json.dumps(NOMINAL))
            keys[group][key] = round(NOMINAL[group][key] * f, 6)
            out.append((f"{group}.{key} x{f}", keys))
    for name, fg, ft in (("gains x0.7, time constants x1.3", 0.7, 1.3),
                         ("gains x1.3, time constants x0.7", 1.3, 0.7)):
        keys = json.loads(json.dumps(NOMINAL))
        for group in ("actuator", "body"):
            g = "gain_mm_per_s_per_v" if group == "actuator" else "gain_m_per_s_per_mm"
            keys[group][g] = round(keys[group][g] * fg, 6)
            keys[group]["time_constant_s"] = round(keys[group]["time_constant_s"] * ft, 6)
        out.append((name, keys))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="store_true", help="only write the .md again from the .json (runs nothing)")
    args = ap.parse_args(argv)
    out = Path(__file__).parent / "results" / "control.json"
    if args.table:
        print(write_table(out, markdown(read_results(out))))
        return 0
    t0 = time.perf_counter()
    results: dict = {"command": "python benchmarks/control.py", **stamp(), "steps": [], "model_error": [],
                     "holding": []}
    for dz in (0.5, 1.0, 2.0, 10.0):
        for c in CONTROLLERS:
            results["steps"].append(step_case(c, {}, 0.5, 0.5 + dz))
    cases = variants()[1:] + [("physical plant", {"model": "physical"}),
                              ("neutral offset +3 mm", {"neutral_offset_mm": 3.0}),
                              ("neutral offset -3 mm", {"neutral_offset_mm": -3.0})]
    for name, keys in cases:
        for c in CONTROLLERS:
            results["model_error"].append({"plant": name, **step_case(c, keys, 0.5, 1.5)})
    for keys in ({}, {"model": "physical"}):
        for c in CONTROLLERS:
            results["holding"].append(hold_case(c, keys))
    results["elapsed_s"] = round(time.perf_counter() - t0, 1)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(write_table(out, markdown(results)).read_text(encoding="utf-8"))
    print(f"written to {out} in {results['elapsed_s']} s", file=sys.stderr)
    return 0


def _cell(r: dict) -> str:
    ratio = "no settling" if r["ratio"] is None else f"{r['ratio']:.2f}"
    return f"{ratio} / {r['overshoot_pct']:.1f} %"


def markdown(results: dict) -> str:
    """benchmarks/results/control.md (docs/controller.md's tables), from the results alone."""
    lines = ["Steps on the identified plant (settling / minimum time, overshoot):", "",
             "| step | minimum time | paper PI | paper PID | ours |", "|---|---|---|---|---|"]
    steps = results["steps"]
    for i in range(0, len(steps), 3):
        pi, pid, ours = steps[i:i + 3]
        lines.append(f"| {ours['target_m'] - ours['start_m']:g} m | {ours['bound_s']:.1f} s | "
                     f"{_cell(pi)} | {_cell(pid)} | {_cell(ours)} |")
    lines += ["", "1 m step with model error (settling / minimum time, overshoot):", "",
              "| plant | paper PI | paper PID | ours |", "|---|---|---|---|"]
    me = results["model_error"]
    for i in range(0, len(me), 3):
        pi, pid, ours = me[i:i + 3]
        lines.append(f"| {ours['plant']} | {_cell(pi)} | {_cell(pid)} | {_cell(ours)} |")
    lines += ["", "Holding 2 m for 10 min, default noise (true RMS error, true piston travel):", "",
              "| plant | paper PI | paper PID | ours |", "|---|---|---|---|"]
    h = results["holding"]
    for i in range(0, len(h), 3):
        cells = [f"{r['rms_mm']:.2f} mm, {r['travel_mm_per_min']:.1f} mm/min" for r in h[i:i + 3]]
        lines.append(f"| {h[i]['plant']} | " + " | ".join(cells) + " |")
    return document("Depth control against the physical limit", results, "\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())

"""How close the physical plant (eq. 3, 4; sim.physical) is to the identified model (eq. 9, 10)
over the paper's identification experiments (§3.2, sim.experiments).

Each trial is run on the physical plant (the "data"); eq. 9 or 10 is simulated from the same
recorded input (u, or x) and compared, as MATLAB's `compare` did for Figures 7 and 8, by the
normalised RMS fit 100 (1 - |y - y_hat| / |y - mean(y)|), on the velocity (the identified
output) and on the position. Also: the paper's identification run on the physical plant, the
eq. 8 linearisation at the terminal speed for comparison, the pressure-load effect, the
near-hover damping, the paper's cascade on both plants and the cost of a 20 ms step. Writes
benchmarks/results/physical_vs_identified.json and prints Markdown tables.

    python benchmarks/physical_vs_identified.py          # the default parameters
    python benchmarks/physical_vs_identified.py --fit    # also re-derive float mass and drag
    python benchmarks/physical_vs_identified.py --table  # the .md again from the .json
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from sim import IdentifiedPlant, PhysicalPlant, PlantConfig, make_plant
from sim.experiments import (EXPERIMENT_1_VOLTAGES_V, EXPERIMENT_2_START_M, EXPERIMENT_2_STEPS_MM,
                             experiment_1, experiment_2, fit_pct, identified_body,
                             identified_piston, identify_first_order)
from stamp import document, read_results, stamp, write_table

K_X, TAU_X = 0.444, 0.09      # eq. 9
K_B, TAU_B = 0.0156, 10.1     # eq. 10
POOL_BOTTOM_M = 5.0


def physical(**keys) -> PlantConfig:
    base = PlantConfig.model_validate({"model": "physical"})
    return base.model_copy(update={"physical": base.physical.model_copy(update=keys)})


def experiment_1_rows(config: PlantConfig, depth_m: float) -> tuple[list[dict], list]:
    rows, trials = [], []
    for u in EXPERIMENT_1_VOLTAGES_V:
        tr = experiment_1(config, u, depth_m)
        v, x = identified_piston(tr, K_X, TAU_X)
        trials.append(tr)
        rows.append({"trial": tr.name, "duration_s": round(float(tr.t_s[-1]), 2),
                     "fit_velocity_pct": round(fit_pct(tr.velocity, v), 2),
                     "fit_position_pct": round(fit_pct(tr.position, x), 2),
                     "speed_mm_s": round(float(np.median(tr.velocity[(tr.t_s > 0.5) & (tr.input != 0.0)])), 4),
                     "speed_eq9_mm_s": round(K_X * u, 4)})
    return rows, trials


def experiment_2_rows(config: PlantConfig) -> tuple[list[dict], list]:
    rows, trials = [], []
    for step in EXPERIMENT_2_STEPS_MM:
        tr = experiment_2(config, step)
        w, z = identified_body(tr, K_B, TAU_B)
        trials.append(tr)
        rows.append({"trial": tr.name, "duration_s": round(float(tr.t_s[-1]), 2),
                     "fit_velocity_pct": round(fit_pct(tr.velocity, w), 2),
                     "fit_position_pct": round(fit_pct(tr.position, z), 2),
                     "speed_m_s": round(float(tr.velocity[-1]), 4),
                     "speed_eq10_m_s": round(float(w[-1]), 4)})
    return rows, trials


def fit_body(guess: tuple[float, float]) -> tuple[float, float]:
    """(m_p, k_d) for which the paper's identification of experiment 2 returns eq. 10 exactly."""
    def mismatch(p: np.ndarray) -> np.ndarray:
        cfg = physical(float_mass_kg=float(p[0]), drag_coefficient_kg_per_m=float(p[1]))
        trials = [experiment_2(cfg, s) for s in EXPERIMENT_2_STEPS_MM]
        k, tau = identify_first_order(trials, "body", (K_B, TAU_B))
        return np.array([k / K_B - 1.0, tau / TAU_B - 1.0])
    sol = least_squares(mismatch, np.array(guess), x_scale=np.array(guess), diff_step=1e-3)
    return float(sol.x[0]), float(sol.x[1])


def step_cost_us(plant, voltages: list[float], repeats: int = 5) -> float:
    """Best-of-repeats mean time of one 20 ms plant step, µs."""
    best = float("inf")
    for _ in range(repeats):
        s = plant.initial_state()
        t0 = time.perf_counter()
        for k, u in enumerate(voltages, start=1):
            s = plant.step(s, u, 0.02, k * 0.02)
        best = min(best, (time.perf_counter() - t0) / len(voltages))
    return best * 1e6


def cost_rows() -> dict:
    # A 200 s closed-loop-like trajectory in free water (no contacts): the inner loop tracking a
    # slow piston sine, voltages recorded once on the physical plant and replayed on both.
    deep = {"water": {"bottom_m": 1000.0}, "initial": {"depth_m": 20.0}}
    phys = PhysicalPlant(PlantConfig.model_validate({"model": "physical", **deep}))
    ident = IdentifiedPlant(PlantConfig.model_validate(deep))
    s, voltages = phys.initial_state(), []
    for k in range(10000):
        x_ref = 10.0 * np.sin(2 * np.pi * k * 0.02 / 40.0)
        u = float(min(max(15.44 * (x_ref - s.piston_mm), -14.0), 14.0))
        voltages.append(u)
        s = phys.step(s, u, 0.02, (k + 1) * 0.02)
    assert s.modes == ("free", "free")
    # Accuracy of the one-substep default against 16 substeps per sample over the first 60 s.
    fine = PhysicalPlant(phys.config, max_substep_s=0.02 / 16)
    a = b = phys.initial_state()
    worst_m = 0.0
    for k, u in enumerate(voltages[:3000], start=1):
        a, b = phys.step(a, u, 0.02, k * 0.02), fine.step(b, u, 0.02, k * 0.02)
        worst_m = max(worst_m, abs(a.depth_m - b.depth_m), 1e-3 * abs(a.piston_mm - b.piston_mm))
    return {"physical_us_per_step": round(step_cost_us(phys, voltages), 2),
            "identified_us_per_step": round(step_cost_us(ident, voltages), 2),
            "substeps_per_20ms_step": 1,
            "max_deviation_from_16_substeps_over_60s_m": float(f"{worst_m:.2e}")}


CASCADE_TRIALS = [("PI", 0.5, 1.5, 300.0), ("PID", 0.5, 1.5, 300.0), ("PI", 3.7, 1.5, 400.0)]


def cascade(config: PlantConfig, controller: str, start_m: float, target_m: float, duration_s: float) -> dict:
    """The paper's cascade (docs/controller.md, Table 1) from rest, noise-free: C_z PI (PID) with the
    trapezoidal integral and a backward-difference derivative, C_x P 15.44 V/mm, |x_ref| <= 25 mm,
    |u| <= 14 V. Overshoot and 5 % settling time as
    docs/design.md#measuring-a-step defines them."""
    cfg = config.model_copy(update={"initial": config.initial.model_copy(update={"depth_m": start_m})})
    plant = make_plant(cfg)
    k_p, k_i, k_d = -9.71, -0.06475, (-32.27 if controller == "PID" else 0.0)
    s = plant.initial_state()
    integral, e_prev = 0.0, target_m - start_m
    n = round(duration_s * 50)
    z = np.empty(n)
    for k in range(n):
        e = target_m - s.depth_m
        integral += 0.5 * (e + e_prev) * 0.02
        x_ref = min(max(k_p * e + k_i * integral + k_d * (e - e_prev) / 0.02, -25.0), 25.0)
        e_prev = e
        u = min(max(15.44 * (x_ref - s.piston_mm), -14.0), 14.0)
        s = plant.step(s, u, 0.02, (k + 1) * 0.02)
        z[k] = s.depth_m
    t = np.arange(1, n + 1) * 0.02
    step = target_m - start_m
    outside = np.nonzero(np.abs(z - target_m) > 0.05 * target_m)[0]
    last = z[t > duration_s - 100.0]
    return {"controller": controller, "start_m": start_m, "target_m": target_m,
            "overshoot_pct": round(float(100 * max(0.0, np.max((z - target_m) * np.sign(step))) / abs(step)), 1),
            "settling_s": round(float(t[outside[-1]]), 1) if len(outside) else 0.0,
            "settled": bool(len(outside) == 0 or t[outside[-1]] < duration_s - 100.0),
            "last_100_s_half_swing_mm": round(float(500 * (last.max() - last.min())), 1)}


def cascade_rows() -> dict:
    plants = {"identified": PlantConfig(), "physical": PlantConfig.model_validate({"model": "physical"}),
              "physical, linear_drag_n_s_per_m 4": physical(linear_drag_n_s_per_m=4.0)}
    return {name: [cascade(cfg, *trial) for trial in CASCADE_TRIALS] for name, cfg in plants.items()}


def identification_rows(trials_1s, trials_1b, trials_2) -> dict:
    kx_s, taux_s = identify_first_order(trials_1s, "piston", (K_X, TAU_X))
    kx_b, taux_b = identify_first_order(trials_1b, "piston", (K_X, TAU_X))
    kb, taub = identify_first_order(trials_2, "body", (K_B, TAU_B))
    return {"eq9_at_surface": {"gain_mm_per_s_per_v": round(kx_s, 5), "time_constant_s": round(taux_s, 5)},
            f"eq9_at_{POOL_BOTTOM_M:g}_m": {"gain_mm_per_s_per_v": round(kx_b, 5), "time_constant_s": round(taux_b, 5)},
            "eq10": {"gain_m_per_s_per_mm": round(kb, 6), "time_constant_s": round(taub, 4)},
            "paper": {"eq9": [K_X, TAU_X], "eq10": [K_B, TAU_B]}}


def mean(rows: list[dict], key: str) -> float:
    return round(float(np.mean([r[key] for r in rows])), 2)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fit", action="store_true",
                        help="re-derive float_mass_kg and drag_coefficient_kg_per_m (about 30 s)")
    parser.add_argument("--table", action="store_true", help="only write the .md again from the .json")
    args = parser.parse_args(argv)
    path = Path(__file__).parent / "results" / "physical_vs_identified.json"
    if args.table:
        print(write_table(path, markdown(read_results(path))))
        return 0
    config = PlantConfig.model_validate({"model": "physical"})
    p = config.physical
    out: dict = {"command": "python benchmarks/physical_vs_identified.py" + (" --fit" if args.fit else ""),
                 **stamp(), "physical_parameters": p.model_dump(mode="json")}

    e1s, t1s = experiment_1_rows(config, 0.0)
    e1b, t1b = experiment_1_rows(config, POOL_BOTTOM_M)
    e2, t2 = experiment_2_rows(config)
    out["experiment_1_at_surface"] = e1s
    out[f"experiment_1_at_{POOL_BOTTOM_M:g}_m"] = e1b
    out["experiment_2"] = e2
    out["experiment_2_start_depth_m"] = EXPERIMENT_2_START_M
    out["identification_of_the_physical_plant"] = identification_rows(t1s, t1b, t2)

    # Eq. 8 taken literally at the mean terminal speed eq. 10 predicts for the trials.
    w0 = K_B * float(np.mean(np.abs(EXPERIMENT_2_STEPS_MM)))
    k_vol_n_per_m = 1e3 * p.volume_gain_n_per_mm
    eq8 = physical(float_mass_kg=TAU_B * k_vol_n_per_m / (1e3 * K_B),
                   drag_coefficient_kg_per_m=k_vol_n_per_m / (1e3 * K_B * 2 * w0))
    e2_eq8, _ = experiment_2_rows(eq8)
    out["eq8_at_terminal_speed"] = {
        "w0_m_s": round(w0, 4), "float_mass_kg": round(eq8.physical.float_mass_kg, 2),
        "drag_coefficient_kg_per_m": round(eq8.physical.drag_coefficient_kg_per_m, 2),
        "experiment_2": e2_eq8}
    if args.fit:
        m_p, k_d = fit_body((p.float_mass_kg, p.drag_coefficient_kg_per_m))
        out["fitted_body"] = {"float_mass_kg": round(m_p, 3), "drag_coefficient_kg_per_m": round(k_d, 3),
                              "criterion": "the paper's identification of experiment 2 returns eq. 10"}

    w_equiv = k_vol_n_per_m / (1e3 * K_B * 2 * p.drag_coefficient_kg_per_m)
    out["linearisation"] = {
        "eq8_speed_matching_the_eq10_gain_m_s": round(w_equiv, 4),
        "eq8_time_constant_there_s": round(p.linearised_body(w_equiv)[1], 2),
        "time_constant_at_1_cm_per_s_s": round(p.linearised_body(0.01)[1], 1),
        "time_constant_at_1_mm_per_s_s": round(p.linearised_body(0.001)[1], 1),
        "terminal_speed_m_s": {f"{s:g} mm": round(p.terminal_speed_m_s(s), 4) for s in (9, 13, 17, 21)}}
    c = p.damping_n_s_per_m
    out["pressure_load"] = {
        "piston_speed_lost_mm_s_per_m": round(1e3 * p.pressure_speed_m_s_per_m, 5),
        "holding_voltage_v_per_m": round(p.pressure_load_n_per_m / p.motor_force_gain_n_per_v, 5),
        "p_loop_shortfall_mm_per_m": round(p.pressure_load_n_per_m / p.motor_force_gain_n_per_v / 15.44, 6),
        "damping_n_s_per_m": round(c, 1)}
    out["paper_cascade"] = cascade_rows()
    out["step_cost"] = cost_rows()

    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(write_table(path, markdown(out)).read_text(encoding="utf-8"))
    print(f"written to {path}", file=sys.stderr)
    return 0


def _fit_table(out: dict) -> str:
    w0 = out["eq8_at_terminal_speed"]["w0_m_s"]
    lines = ["Fit of the identified model (eq. 9 / eq. 10) to the physical plant (eq. 3 / eq. 4), "
             "normalised RMS fit %", "",
             "| experiment | trial | duration | fit, velocity | fit, position | speed: physical / identified |",
             "|---|---|---|---|---|---|"]
    for label, rows, unit in (("1, float at the surface", out["experiment_1_at_surface"], "mm/s"),
                              (f"1, float held at {POOL_BOTTOM_M:g} m", out[f"experiment_1_at_{POOL_BOTTOM_M:g}_m"],
                               "mm/s"),
                              (f"2, from {out['experiment_2_start_depth_m']:g} m", out["experiment_2"], "m/s"),
                              (f"2, eq. 8 at w_0 = {w0:.3f} m/s", out["eq8_at_terminal_speed"]["experiment_2"],
                               "m/s")):
        for r in rows:
            phys_speed, ident_speed = [v for k, v in r.items() if k.startswith("speed")]
            lines.append(f"| {label} | {r['trial'].split(' at ')[0].split(' from ')[0]} | {r['duration_s']:.1f} s | "
                         f"{r['fit_velocity_pct']:.1f} % | {r['fit_position_pct']:.1f} % | "
                         f"{phys_speed:+.3f} / {ident_speed:+.3f} {unit} |")
        lines.append(f"| {label} | **mean** | | **{mean(rows, 'fit_velocity_pct'):.1f} %** | "
                     f"**{mean(rows, 'fit_position_pct'):.1f} %** | |")
    return "\n".join(lines)


def _identification_table(out: dict) -> str:
    ident = out["identification_of_the_physical_plant"]
    b = ident[f"eq9_at_{POOL_BOTTOM_M:g}_m"]
    return "\n".join([
        "The paper's identification (§3.2) run on the physical plant:", "",
        "| model | gain | time constant | paper |", "|---|---|---|---|",
        f"| eq. 9, at the surface | {ident['eq9_at_surface']['gain_mm_per_s_per_v']:.4f} mm/s/V | "
        f"{ident['eq9_at_surface']['time_constant_s']:.4f} s | 0.444, 0.09 |",
        f"| eq. 9, at {POOL_BOTTOM_M:g} m | {b['gain_mm_per_s_per_v']:.4f} mm/s/V | "
        f"{b['time_constant_s']:.4f} s | 0.444, 0.09 |",
        f"| eq. 10 | {ident['eq10']['gain_m_per_s_per_mm']:.5f} m/s/mm | "
        f"{ident['eq10']['time_constant_s']:.3f} s | 0.0156, 10.1 |"])


def _cascade_table(out: dict) -> str:
    lines = ["The paper's cascade (docs/controller.md) on both plants, noise-free, from rest:", "",
             "| plant | controller | step | overshoot | 5 % settling | half swing, last 100 s |",
             "|---|---|---|---|---|---|"]
    for name, rows in out["paper_cascade"].items():
        for r in rows:
            settling = f"{r['settling_s']:.1f} s" if r["settled"] else "not settled"
            lines.append(f"| {name} | {r['controller']} | {r['start_m']:g} m -> {r['target_m']:g} m | "
                         f"{r['overshoot_pct']:.1f} % | {settling} | {r['last_100_s_half_swing_mm']:.1f} mm |")
    return "\n".join(lines)


def markdown(out: dict) -> str:
    """benchmarks/results/physical_vs_identified.md (docs/model.md's figures), from the results alone."""
    cost = out["step_cost"]
    lines = [f"Step cost (20 ms): physical {cost['physical_us_per_step']:.1f} µs, identified "
             f"{cost['identified_us_per_step']:.1f} µs; one substep per sample deviates by at most "
             f"{cost['max_deviation_from_16_substeps_over_60s_m']:.1e} m from 16 over 60 s."]
    if "fitted_body" in out:
        f, p = out["fitted_body"], out["physical_parameters"]
        lines.append(f"Fitted body: float_mass_kg {f['float_mass_kg']:.3f}, drag_coefficient_kg_per_m "
                     f"{f['drag_coefficient_kg_per_m']:.3f} (defaults {p['float_mass_kg']}, "
                     f"{p['drag_coefficient_kg_per_m']})")
    return document("The physical plant against the identified model", out, _fit_table(out),
                    _identification_table(out), _cascade_table(out), "\n".join(lines))

if __name__ == "__main__":
    sys.exit(main())

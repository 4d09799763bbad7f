"""The campaign's summaries, its criteria as pass/fail, and its Markdown
(benchmarks/campaign.py flies the runs; this reads only their rows).

Per (class, controller): counts and median / worst of each figure. Per controller: the criteria
below, each with the worst case named.
"""
from __future__ import annotations

import math
import statistics

from stamp import document

# the criteria: the campaign's target of docs/design.md#targets, with the number of runs, the
# median hold and the steady offset beside it
MIN_RUNS = 500
OVERSHOOT_MAX_PCT = {"pm30": 2.0, "x0.5-2": 5.0, "physical": 5.0}
RATIO_MAX = {"pm30": 1.3, "x0.5-2": 2.0, "physical": 2.5}
HOLD_RMS_MAX_MM = {"identified": 3.0, "physical": 5.0}
HOLD_RMS_MEDIAN_MAX_MM = 1.0  # identified-model floats
STEADY_OFFSET_MAX_MM = 5.0

CLASSES = ("nominal", "physical", "offsets/drifts", "±30 %", "x0.5-x2", "pairs", "sensors")
DIVE_BANDS = (("pm30", "within ±30 %"), ("x0.5-2", "within x0.5-x2"),
              ("physical", "physical (vs nominal minimum)"))
HOLD_MODELS = (("identified", "identified-model floats"), ("physical", "physical plant"))


def _stats(values: list[float]) -> tuple[float | None, float | None]:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return (statistics.median(v), max(v)) if v else (None, None)


def summarise(rows: list[dict]) -> list[dict]:
    """Per (class, controller): counts and median / worst of each figure."""
    out = []
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    for cls in (*CLASSES, "all"):
        for c in controllers:
            rs = [r for r in rows if r["controller"] == c and (cls == "all" or r["class"] == cls)]
            if rs:
                out.append(_summary(cls, c, rs))
    return out


def _summary(cls: str, controller: str, rs: list[dict]) -> dict:
    """One summary row: the runs `rs` of one class and controller."""
    dives = [d for r in rs for d in r.get("dives", [])]
    holds = [h for r in rs for h in r.get("holds", [])]
    ratio = _stats([d["ratio"] for d in dives])
    over = _stats([d["overshoot_pct"] for d in dives])
    rms = _stats([1000 * h["rms_error_m"] for h in holds if h["rms_error_m"] is not None])
    off = _stats([1000 * abs(h["steady_offset_m"]) for h in holds if h["steady_offset_m"] is not None])
    return {"class": cls, "controller": controller, "runs": len(rs),
            "aborts": sum(r["status"] != "completed" for r in rs),
            "drop_weights": sum(bool(r.get("drop_weight")) for r in rs),
            "dives": len(dives), "unsettled_dives": sum(d["ratio"] is None for d in dives),
            "ratio_median": ratio[0], "ratio_worst": ratio[1],
            "overshoot_pct_median": over[0], "overshoot_pct_worst": over[1],
            "holds": len(holds), "hold_rms_mm_median": rms[0], "hold_rms_mm_worst": rms[1],
            "steady_offset_mm_median": off[0], "steady_offset_mm_worst": off[1]}


def _worst(items: list[tuple[float, dict, dict]]) -> str:
    if not items:
        return ""
    v, r, seg = max(items, key=lambda i: i[0])
    return f"{v:.3g} ({r['float']}, {r['mission']} seed {r['seed']}, segment {seg['segment']})"


def criteria(rows: list[dict], controller: str) -> list[dict]:
    """The campaign's criteria for one controller: [{name, passed, detail}]."""
    rs = [r for r in rows if r["controller"] == controller]
    return [_fault_free(rs), *_dive_criteria(rs), *_hold_criteria(rs), *_offset_criteria(rs)]


def _fault_free(rs: list[dict]) -> dict:
    bad = [r for r in rs if r["status"] != "completed" or r.get("drop_weight")]
    return {"name": f"fault-free: >= {MIN_RUNS} runs, no abort, no drop weight",
            "passed": len(rs) >= MIN_RUNS and not bad,
            "detail": f"{len(rs)} runs, {sum(r['status'] != 'completed' for r in rs)} aborted or "
                      f"failed, {sum(bool(r.get('drop_weight')) for r in rs)} drop weights"}


def _dive_criteria(rs: list[dict]) -> list[dict]:
    """Overshoot and settling of the dives, per band of model error (none for an empty band)."""
    out = []
    for band, label in DIVE_BANDS:
        dives = [(d, r) for r in rs if r["band"] == band for d in r.get("dives", [])]
        if dives:
            out += _band_criteria(dives, band, label)
    return out


def _band_criteria(dives: list[tuple[dict, dict]], band: str, label: str) -> list[dict]:
    o_max, q_max = OVERSHOOT_MAX_PCT[band], RATIO_MAX[band]
    over = [(d["overshoot_pct"], r, d) for d, r in dives if d["overshoot_pct"] is not None]
    ratio = [(d["ratio"], r, d) for d, r in dives if d["ratio"] is not None]
    unsettled = sum(d["ratio"] is None for d, _ in dives)
    n_over = sum(v > o_max for v, _, _ in over)
    n_ratio = sum(v > q_max for v, _, _ in ratio)
    return [{"name": f"dives {label}: overshoot <= {o_max:g} %", "passed": n_over == 0,
             "detail": f"{n_over} of {len(over)} dives over; worst {_worst(over)}"},
            {"name": f"dives {label}: settling <= {q_max:g}x minimum",
             "passed": n_ratio == 0 and unsettled == 0,
             "detail": f"{n_ratio} of {len(dives)} dives over, {unsettled} unsettled; "
                       f"worst {_worst(ratio)}"}]


def _hold_criteria(rs: list[dict]) -> list[dict]:
    """Hold RMS on the identified-model floats (and its median) and on the physical plant."""
    out = []
    for model, label in HOLD_MODELS:
        holds = [(h, r) for r in rs if (r["band"] == "physical") == (model == "physical")
                 for h in r.get("holds", []) if h["rms_error_m"] is not None]
        if holds:
            out += _model_hold_criteria(holds, model, label)
    return out


def _model_hold_criteria(holds: list[tuple[dict, dict]], model: str, label: str) -> list[dict]:
    lim = HOLD_RMS_MAX_MM[model]
    rms = [(1000 * h["rms_error_m"], r, h) for h, r in holds]
    n = sum(v > lim for v, _, _ in rms)
    out = [{"name": f"holds {label}: RMS <= {lim:g} mm", "passed": n == 0,
            "detail": f"{n} of {len(rms)} holds over; worst {_worst(rms)}"}]
    if model == "identified":
        med = statistics.median(v for v, _, _ in rms)
        out.append({"name": f"holds {label}: median RMS <= {HOLD_RMS_MEDIAN_MAX_MM:g} mm",
                    "passed": med <= HOLD_RMS_MEDIAN_MAX_MM, "detail": f"median {med:.3g} mm"})
    return out


def _offset_criteria(rs: list[dict]) -> list[dict]:
    offs = [(1000 * abs(h["steady_offset_m"]), r, h) for r in rs for h in r.get("holds", [])
            if h["steady_offset_m"] is not None]
    if not offs:
        return []
    n = sum(v > STEADY_OFFSET_MAX_MM for v, _, _ in offs)
    return [{"name": f"holds: steady offset <= {STEADY_OFFSET_MAX_MM:g} mm", "passed": n == 0,
             "detail": f"{n} of {len(offs)} holds over; worst {_worst(offs)}"}]


def _f(x: float | None, fmt: str = ".2f") -> str:
    return "-" if x is None else format(x, fmt)


def markdown(results: dict) -> str:
    """benchmarks/results/campaign.md, from the results alone."""
    lines = [f"{results['runs']} runs in {results['wall_s']:.0f} s of wall time with "
             f"{results['workers']} workers.", "",
             "Settling: 5 % settling on the truth / the true plant's minimum rest-to-rest time "
             "(physical: the nominal model's). Hold RMS and steady offset (|mean error| over the "
             "hold's last half) on the truth. Each cell: median / worst.", "",
             "| class | controller | runs | aborts | drop weights | dives (unsettled) | settling / min | "
             "overshoot % | holds | hold RMS mm | steady offset mm |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in results["summary"]:
        lines.append(
            f"| {s['class']} | {s['controller']} | {s['runs']} | {s['aborts']} | {s['drop_weights']} | "
            f"{s['dives']} ({s['unsettled_dives']}) | {_f(s['ratio_median'])} / {_f(s['ratio_worst'])} | "
            f"{_f(s['overshoot_pct_median'], '.1f')} / {_f(s['overshoot_pct_worst'], '.1f')} | {s['holds']} | "
            f"{_f(s['hold_rms_mm_median'])} / {_f(s['hold_rms_mm_worst'])} | "
            f"{_f(s['steady_offset_mm_median'])} / {_f(s['steady_offset_mm_worst'])} |")
    for c, crit in results["criteria"].items():
        lines += ["", f"The campaign's criteria, controller {c}:", "",
                  "| criterion | result | detail |", "|---|---|---|"]
        lines += [f"| {k['name']} | {'pass' if k['passed'] else 'FAIL'} | {k['detail']} |" for k in crit]
    aborted = [r for r in results["rows"] if r["status"] != "completed" or r.get("drop_weight")]
    if aborted:
        lines += ["", "Aborted runs and drop weights:", "", "| controller | float | mission | seed | "
                  "exit | drop weight | reason |", "|---|---|---|---|---|---|---|"]
        lines += [f"| {r['controller']} | {r['float']} | {r['mission']} | {r['seed']} | {r['exit_status']} | "
                  f"{_f(r.get('drop_weight_t_s'), '.1f')} | {r['reason']} |" for r in aborted]
    return document("Campaign", results, "\n".join(lines))

"""The sweep's summary: per segment percentiles over the runs that completed it, outcomes and
abort causes, failures, the worst runs; and the lines `profiler sweep` prints of it."""
from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from profiler.tools.sweep.runs import RunResult
from profiler.tools.sweep.spec import PlantSpec, RunPlan

__all__ = ["MAX_LISTED_PER_KIND", "PERCENTILES", "SEGMENT_METRICS", "WORST_CRITERIA",
           "format_summary", "reason_group", "summarise"]

PERCENTILES = (5, 50, 95)
# per segment, what the summary gives percentiles of (over the runs that completed it)
SEGMENT_METRICS = ("duration_s", "settling_s", "overshoot_pct", "rms_error_m", "max_abs_error_m",
                   "final_error_m", "piston_travel_mm", "piston_travel_mm_per_min")
# the worst runs kept per criterion: (metric, which segments, in words)
WORST_CRITERIA = (("settling_s", ("dive", "profile"), "longest settling time"),
                  ("overshoot_pct", ("dive", "profile"), "largest overshoot"),
                  ("rms_error_m", ("hold",), "largest holding error (RMS)"),
                  ("piston_travel_mm_per_min", ("hold",), "most piston travel while holding"))
MAX_LISTED_PER_KIND = 20  # failed and aborted runs listed (and their plant files written)


_NUMBER = re.compile(r"(?<![\w.])[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?(?![\w])")


def reason_group(reason: str) -> str:
    """An abort reason with its numbers as '#': 'depth 4.612 m beyond max_depth_m 4.5 m' and
    'depth 4.530 m beyond ...' are the same cause."""
    return _NUMBER.sub("#", reason.removeprefix("surfaced after abort: "))


def _finite(x: Any) -> float | None:
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) else None


def _stats(values: Sequence[tuple[float, int]]) -> dict[str, Any]:
    """Percentiles of (value, run) pairs, and the run with the largest value."""
    if not values:
        return {"n": 0}
    x = np.array([v for v, _ in values])
    p = np.percentile(x, PERCENTILES)
    worst = max(values, key=lambda vr: (vr[0], -vr[1]))
    return {"n": len(values), **{f"p{q}": float(v) for q, v in zip(PERCENTILES, p)},
            "max": worst[0], "max_run": worst[1]}


def summarise(plans: Sequence[RunPlan], results: Sequence[RunResult], spec: PlantSpec,
              segments: Sequence[tuple[str, str]], meta: dict[str, Any], worst: int = 3) -> dict[str, Any]:
    """The sweep's summary (summary.json without its `execution` and `files` parts): per
    segment percentiles over the runs that completed it, outcomes and abort causes, failures,
    the worst runs. Deterministic: the same plans and results give the same summary."""
    by_index = {r.index: r for r in results}
    done = [by_index[p.index] for p in plans if p.index in by_index]
    return {"sweep": meta, "outcomes": _outcomes(len(plans), done), "aborts": _aborts(done),
            "failures": [{"run": r.index, "sensor_seed": r.sensor_seed, "error": r.reason,
                          "traceback": r.error} for r in done if r.status == "failed"],
            "segments": [_segment_row(i, kind, description, done)
                         for i, (kind, description) in enumerate(segments)],
            "parameters": _parameters(spec, plans), "worst": _worst(done, worst)}


def _outcomes(planned: int, done: Sequence[RunResult]) -> dict[str, Any]:
    """How many runs ended how, and their shares of the finished runs."""
    count = {k: sum(r.status == k for r in done) for k in ("completed", "aborted", "unfinished", "failed")}
    return {"runs": planned, "finished": len(done), "not_run": planned - len(done), **count,
            **{f"{k}_share": (v / len(done) if done else None) for k, v in count.items()}}


def _aborts(done: Sequence[RunResult]) -> list[dict[str, Any]]:
    """The aborted runs grouped by cause (reason_group), most frequent first, with the
    segments they aborted in."""
    groups: dict[str, list[RunResult]] = {}
    for r in done:
        if r.status == "aborted":
            groups.setdefault(reason_group(r.reason), []).append(r)
    aborts = []
    for cause, rs in sorted(groups.items(), key=lambda kv: (-len(kv[1]), kv[0])):
        where: dict[str, int] = {}
        for r in rs:
            seg = next((s for s in r.segments if s["outcome"] == "aborted"), None)
            name = f"{seg['segment']} {seg['description']}" if seg else "outside a segment"
            where[name] = where.get(name, 0) + 1
        aborts.append({"cause": cause, "runs": len(rs), "share": len(rs) / len(done),
                       "segments": dict(sorted(where.items(), key=lambda kv: -kv[1])),
                       "example": rs[0].reason, "example_runs": [r.index for r in rs[:10]]})
    return aborts


def _segment_row(i: int, kind: str, description: str, done: Sequence[RunResult]) -> dict[str, Any]:
    """Segment i over the runs: how many reached, completed and aborted it, and the
    percentiles of SEGMENT_METRICS over those that completed it."""
    per = [next((s for s in r.segments if s["segment"] == i), None) for r in done]
    reached = [(s, r) for s, r in zip(per, done) if s is not None]
    completed = [(s, r) for s, r in reached if s["outcome"] == "done"]
    row: dict[str, Any] = {"segment": i, "kind": kind, "description": description,
                           "reached": len(reached), "done": len(completed),
                           "aborted": sum(s["outcome"] == "aborted" for s, _ in reached)}
    for m in SEGMENT_METRICS:
        vals = [(v, r.index) for s, r in completed if (v := _finite(s.get(m))) is not None]
        if vals:
            row[m] = _stats(vals)
    return row


def _parameters(spec: PlantSpec, plans: Sequence[RunPlan]) -> dict[str, Any]:
    """Each drawn key: its distribution and the percentiles of what the runs drew."""
    params = {}
    for j, d in enumerate(spec.draws):
        vals = [(v, p.index) for p in plans if (v := _finite(p.drawn[j])) is not None]
        entry: dict[str, Any] = {"distribution": {d.distribution.name: d.distribution.model_dump()}}
        if vals:
            s = _stats(vals)
            entry.update({k: s[k] for k in ("n", *(f"p{q}" for q in PERCENTILES))})
            entry["min"] = min(v for v, _ in vals)
            entry["max"] = s["max"]
        params[d.name] = entry
    return params


def _worst(done: Sequence[RunResult], k: int) -> list[dict[str, Any]]:
    """Failed and aborted runs first (up to MAX_LISTED_PER_KIND each), then the k worst
    completed runs by each of WORST_CRITERIA; one entry per run, its reasons together."""
    entries: dict[int, dict[str, Any]] = {}

    def add(r: RunResult, why: str) -> None:
        e = entries.setdefault(r.index, {"run": r.index, "sensor_seed": r.sensor_seed,
                                         "status": r.status, "why": []})
        e["why"].append(why)

    for status in ("failed", "aborted", "unfinished"):
        for r in [r for r in done if r.status == status][:MAX_LISTED_PER_KIND]:
            add(r, f"{status}: {r.reason.splitlines()[0] if r.reason else ''}")
    completed = [r for r in done if r.status == "completed"]
    for metric, kinds, words in WORST_CRITERIA:
        scored = []
        for r in completed:
            cands = [(v, s) for s in r.segments if s["kind"] in kinds and s["outcome"] == "done"
                     and (v := _finite(s.get(metric))) is not None]
            if cands:
                v, s = max(cands, key=lambda vs: vs[0])
                scored.append((v, r, s))
        scored.sort(key=lambda t: (-t[0], t[1].index))
        for v, r, s in scored[:k]:
            add(r, f"{words}: {_metric_text(metric, v)} in segment {s['segment']} ({s['description']})")
    return list(entries.values())


def _metric_text(metric: str, v: float) -> str:
    if metric.endswith("_m"):
        return f"{v * 1000:.1f} mm"
    unit = {"_s": "s", "_pct": "%", "_per_min": "mm/min", "_mm": "mm"}
    for suffix, u in unit.items():
        if metric.endswith(suffix):
            return f"{v:.1f} {u}"
    return f"{v:g}"


def _pct_text(stats: dict[str, Any] | None, scale: float = 1.0, digits: int = 1) -> str:
    if not stats or not stats.get("n"):
        return "-"
    p = [stats[f"p{q}"] * scale for q in PERCENTILES]
    return f"{p[1]:.{digits}f} [{p[0]:.{digits}f}, {p[2]:.{digits}f}]"


def format_summary(summary: dict[str, Any]) -> list[str]:
    """The summary as the lines `profiler sweep` prints."""
    o = summary["outcomes"]
    n = max(o["finished"], 1)
    lines = [f"outcomes: {o['completed']} completed ({100 * o['completed'] / n:.1f} %), "
             f"{o['aborted']} aborted ({100 * o['aborted'] / n:.1f} %), {o['failed']} failed"
             + (f", {o['unfinished']} unfinished" if o["unfinished"] else "")
             + (f"; {o['not_run']} not run (interrupted)" if o["not_run"] else "")]
    for a in summary["aborts"]:
        where = ", ".join(f"segment {k}: {v}" for k, v in a["segments"].items())
        lines.append(f"  aborted, {a['runs']} run{'s' if a['runs'] > 1 else ''} ({100 * a['share']:.1f} %): "
                     f"{a['cause']} [{where}]")
    for f in summary["failures"][:MAX_LISTED_PER_KIND]:
        lines.append(f"  FAILED run {f['run']} (seed {f['sensor_seed']}): {f['error'].splitlines()[0]}")
    lines.append("per segment, over the runs that completed it: median [5th, 95th percentile]")
    lines.append(f"{'seg':>3}  {'segment':<24} {'done':>9}  {'settle s':<20} {'overshoot %':<20} "
                 f"{'rms err mm':<20} {'piston mm/min':<20}")
    for s in summary["segments"]:
        lines.append(f"{s['segment']:>3}  {s['description'][:24]:<24} {s['done']:>4}/{o['finished']:<4}  "
                     f"{_pct_text(s.get('settling_s')):<20} {_pct_text(s.get('overshoot_pct')):<20} "
                     f"{_pct_text(s.get('rms_error_m'), 1000.0):<20} "
                     f"{_pct_text(s.get('piston_travel_mm_per_min')):<20}")
    return lines

"""The fault matrix: each fault of the plant file at a few times and depths, through
`profiler simulate`, and what the float did (docs/faults.md).

For each run: when the fault was first detected (the first `fault` or `abort` event after
it started), what the float did (rode through or aborted, the drop weight), whether it was
at the surface at the end (the simulator's truth) and whether the log passes the log
checker. Writes benchmarks/results/faults.json and .md, docs/faults.md's table.

    python benchmarks/faults.py
    python benchmarks/faults.py --table    # the .md again from the .json
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))  # stamp, when loaded by path (tests/test_faults.py)

from profiler.cli import main as profiler  # noqa: E402
from profiler.log import read_log  # noqa: E402
from stamp import document, read_results, stamp, write_table  # noqa: E402

CHECK_LOG = ROOT.parent / "shared" / "tools" / "check_log.py"

#: (kind, parameters) as written in a plant file; at_s is added per scenario.
FAULTS = [
    ("depth_dropout", {"duration_s": 30}),
    ("depth_frozen", {}),
    ("depth_spike", {"magnitude_m": 1.0}),
    ("depth_drift", {"rate_m_per_s": 0.001}),
    ("piston_frozen", {}),
    ("piston_stall", {}),
    ("leak", {"rate_mm_per_min": 3.0}),
    ("leak", {"rate_mm_per_min": 0.5}),
    ("link_silence", {"duration_s": 5}),
    ("piston_noise_burst", {"duration_s": 10, "std_mm": 3.0}),
    ("piston_noise_burst", {"duration_s": 10, "std_mm": 20.0}),
    ("sample_corrupt", {"duration_s": 1}),
    ("density_layer", {"neutral_step_mm": -2.0}),
]
#: (name, at_s, mission): a fault while diving, and one while holding at depth.
SCENARIOS = [
    ("diving to 3 m", 8.0, 3.0),
    ("holding 2 m", 60.0, 2.0),
]


def mission(depth_m: float) -> str:
    return (f"name: faults\nlimits: {{max_depth_m: 4.5}}\nsegments:\n  - dive: {{depth_m: {depth_m}}}\n"
            "  - hold: {duration_s: 240}\n  - surface: {}\n")


def run(workdir: Path, kind: str, params: dict, at_s: float, depth_m: float) -> dict:
    name = f"{kind}-{'-'.join(f'{v}' for v in params.values())}-{at_s:g}"
    m = workdir / f"{name}.yaml"
    m.write_text(mission(depth_m))
    p = workdir / f"{name}.plant.yaml"
    p.write_text(json.dumps({"faults": [{"kind": kind, "at_s": at_s, **params}]}))
    log = workdir / f"{name}.mcap"
    with contextlib.redirect_stdout(io.StringIO()):
        status = profiler(["simulate", str(m), "--plant", str(p), "--log", str(log)])
    c = read_log(log)
    events = c.topic("/mission/event")
    after = [e for e in events if e["t_s"] >= at_s - 1e-9 and e["kind"] in ("fault", "abort")]
    first = after[0] if after else None
    abort = next((e for e in events if e["kind"] == "abort"), None)
    return {
        "fault": kind, "parameters": params, "at_s": at_s, "depth_m": depth_m, "exit_status": status,
        "detected_after_s": round(first["t_s"] - at_s, 2) if first else None,
        "detected_as": _detected_as(first),
        "aborted": abort is not None, "abort_reason": abort["reason"] if abort else None,
        "drop_weight": any(e["kind"] == "drop_weight" for e in events),
        "surfaced": c.topic("/sim/truth")[-1]["depth_m"] < 0.2,
        "log_complete": not c.truncated, "check_log_ok": check_log(log),
    }


def _detected_as(first: dict | None) -> str | None:
    """The detector that fired first (a fault's name), or the abort's reason; None: nothing."""
    if first is None:
        return None
    return first["reason"].split(":")[0] if first["kind"] == "fault" else first["reason"]


def check_log(log: Path) -> str | None:
    """The log checker's verdict ("ok", "ok (null readings)" or its problems); None without it."""
    if not CHECK_LOG.exists():
        return None
    r = subprocess.run([sys.executable, str(CHECK_LOG), str(log), "--sim"], capture_output=True, text=True)
    problems = [line for line in r.stdout.splitlines() if not line.startswith(str(log))]
    # The checker does not yet accept docs/log.md's null for a missing reading.
    known = all("=None has the wrong type" in line and ("depth_m" in line or "piston_mm" in line)
                for line in problems)
    return "ok" if r.returncode == 0 else "ok (null readings)" if known else "; ".join(problems)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", action="store_true", help="only write the .md again from the .json (runs nothing)")
    args = ap.parse_args(argv)
    out = Path(__file__).parent / "results" / "faults.json"
    if args.table:
        print(write_table(out, markdown(read_results(out))))
        return 0
    results = {"command": "python benchmarks/faults.py", **stamp()}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for kind, params in FAULTS:
            for _, at_s, depth_m in SCENARIOS:
                rows.append(run(Path(tmp), kind, params, at_s, depth_m))
    results["runs"] = rows
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(write_table(out, markdown(results)).read_text(encoding="utf-8"))
    print(f"written to {out}", file=sys.stderr)
    return 0


def markdown(results: dict) -> str:
    """benchmarks/results/faults.md (docs/faults.md's table), from the results alone."""
    lines = ["| fault | when | detected as | after | what the float did | surfaced | log |",
             "|---|---|---|---|---|---|---|"]
    for r in results["runs"]:
        when = next(n for n, a, _ in SCENARIOS if a == r["at_s"])
        params = ", ".join(f"{k} {v}" for k, v in r["parameters"].items())
        did = ("aborted" if r["aborted"] else "rode through") + (", drop weight" if r["drop_weight"] else "")
        after = "-" if r["detected_after_s"] is None else f"{r['detected_after_s']:g} s"
        log_ok = r["check_log_ok"] if r["log_complete"] and r["check_log_ok"] else "PROBLEM"
        lines.append(f"| {r['fault']} ({params}) | {when} | {r['detected_as'] or 'not detected'} | {after} | "
                     f"{did} (exit {r['exit_status']}) | {'yes' if r['surfaced'] else 'NO'} | {log_ok} |")
    return document("The fault matrix", results, "\n".join(lines))

if __name__ == "__main__":
    sys.exit(main())

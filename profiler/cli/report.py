"""`profiler report`: per segment, what a logged mission asked and what happened."""
from __future__ import annotations

import argparse
import json
import sys

from profiler.cli.common import EXIT_OK, embedded, print_summary, read_run_log


def add_parser(sub: "argparse._SubParsersAction") -> None:
    r = sub.add_parser("report", help="per segment, what a logged mission asked and what happened")
    r.add_argument("source", metavar="LOG.mcap", help="the run log")
    r.add_argument("--json", action="store_true", help="print the report as JSON")
    r.set_defaults(command_fn=command)


def command(args: argparse.Namespace) -> int:
    from profiler.log import FLOAT_STATE
    from profiler.tools.report import report

    contents = read_run_log(args.source, FLOAT_STATE)
    config, mission = embedded(contents, need_mission=False)
    rep = report(contents, config, mission)
    if args.json:
        print(json.dumps(rep.as_dict(), indent=1))
        return EXIT_OK
    print(f"{rep.path}: mission {rep.mission or '?'}, controller {rep.controller or '?'}, "
          + (f"simulated, seed {rep.seed}" if rep.simulated else "on the float")
          + f", {rep.ticks} ticks")
    print_summary(rep, sys.stdout)
    _print_calibration(contents.metadata.get("calibration"))
    for ev in rep.events:
        seg = f" in segment {ev['segment']}" if ev.get("segment") is not None else ""
        print(f"{ev['kind']} at {ev['t_s']:.2f} s{seg}: {ev.get('reason', '')}")
    for f in rep.faults:
        rest = ", ".join(f"{k} {v}" for k, v in f.items() if k not in ("kind", "at_s"))
        print(f"injected fault: {f.get('kind')} at {f.get('at_s')} s" + (f" ({rest})" if rest else ""))
    what = {"done": "completed", "aborted": f"ABORTED ({rep.reason})"}.get(
        rep.final_state, f"did not finish, last state {rep.final_state} ({rep.reason})")
    print(f"mission {rep.mission or '?'} {what}: {rep.duration_s:.1f} s"
          + (" [truncated log]" if rep.truncated else ""))
    return EXIT_OK


def _print_calibration(cal: dict[str, str] | None) -> None:
    """The calibration the run started from, as its log's metadata records it."""
    if not cal:
        return
    print(f"started calibrated ({cal.get('from', '?')}, {cal.get('file', '?')}): neutral piston "
          f"{float(cal['neutral_piston_mm']):+.4f} mm at {float(cal['depth_m']):g} m, drift "
          f"{float(cal['neutral_drift_mm_per_m']):+.4f} mm/m, uncertainty {float(cal['uncertainty_mm']):.4f} mm")

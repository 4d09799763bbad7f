"""`profiler identify`: the float's model (eq. 9, 10) fitted to the experiment trials in run logs."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from common.errors import InputError, Problem
from profiler.cli.common import EXIT_INPUT, EXIT_OK, embedded, matplotlib_missing, read_run_log


def add_parser(sub: "argparse._SubParsersAction") -> None:
    i = sub.add_parser("identify", help="fit the float's model (eq. 9, 10) to the experiment trials "
                                        "(actuator_step, piston_step) in run logs")
    i.add_argument("logs", nargs="+", metavar="LOG.mcap", help="run logs with the experiment trials")
    i.add_argument("--out", metavar="MODEL.yaml",
                   help="write the identified model: a plant file (simulate --plant) and a float "
                        "configuration (--config)")
    i.add_argument("--plot", metavar="FIT.png",
                   help="figures of data and model like the paper's Figures 7 and 8, one per "
                        "experiment: FIT-actuator.png, FIT-body.png (needs matplotlib)")
    i.add_argument("--output", choices=("position", "velocity"), default="position",
                   help="what the simulated model is fitted to: the measured position (piston, depth; "
                        "the default, white sensor noise) or its centred differences (the paper's way)")
    i.add_argument("--json", action="store_true", help="print every number as JSON instead of the report")
    i.set_defaults(command_fn=command)


def _check(result, logs: list[str]) -> None:
    """InputError when there was nothing to fit."""
    if not sum(result.trial_counts.values()) and not result.left_out:
        raise InputError([Problem("no experiment trials in this log (no trial_start / trial_end "
                                  "events of actuator_step or piston_step segments: fly "
                                  "missions/experiment-actuator.yaml and missions/experiment-body.yaml)",
                                  path) for path in logs])
    if result.actuator is None and result.body is None:
        raise InputError(Problem(f"every trial was left out ({len(result.left_out)}): nothing to fit",
                                 ", ".join(logs)))


def _write_model(result, args: argparse.Namespace) -> None:
    from profiler.tools import identify

    text = identify.model_yaml(result, "profiler identify " + " ".join(args.logs) + f" --out {args.out}")
    out = Path(args.out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
    except OSError as e:
        raise InputError(Problem(f"cannot write the model: {e.strerror or e}", str(out))) from None
    if not args.json:
        print(f"wrote {out}: a plant file (profiler simulate --plant {out}) and a float "
              f"configuration (--config {out})")


def command(args: argparse.Namespace) -> int:
    from profiler.tools import identify
    from profiler.log import FLOAT_STATE, MISSION_EVENT

    plot = None
    if args.plot:
        try:
            from profiler.tools.identify import plot
        except ModuleNotFoundError as e:
            if not matplotlib_missing(e, "identify --plot"):
                raise
            return EXIT_INPUT
    logs = []
    for path in args.logs:
        contents = read_run_log(path, FLOAT_STATE, MISSION_EVENT)
        config, _ = embedded(contents, need_mission=False)
        logs.append((contents, config))
    result = identify.identify(logs, output=args.output)
    for problem in result.left_out + result.notes:
        print(f"{problem}", file=sys.stderr)
    _check(result, args.logs)
    for caution in identify.cautions(result):
        print(f"profiler identify: warning: {caution}", file=sys.stderr)
    print(json.dumps(identify.as_dict(result), indent=1) if args.json else identify.summary(result))
    if args.out:
        _write_model(result, args)
    if plot is not None:
        for path in plot.save(result, args.plot):
            if not args.json:
                print(f"wrote {path}")
    return EXIT_OK

"""The serial link's latency and the real-time loop's jitter over a 10-minute emulated mission.

    python benchmarks/link_latency.py [--speed 1.0] [--out benchmarks/results/link_latency.json]
    python benchmarks/link_latency.py --table     # the .md again from the .json

The real firmware runs in simavr at real time (sim.hil, `--speed 1`), against the simulated
plant, and `profiler run --hal serial` flies a pool mission of holds at 1 to 3 m (about
10 minutes) over the pseudo-terminal, as a separate process, as on the float. Everything is
read back from the run's log:

- loop latency, board-measured: from the firmware sending a TELEMETRY frame to it receiving
  the MOTOR frame that answers it (its micros() clock; /float/link loop_latency_s): the whole
  loop, UART both ways (a 32-byte frame takes 2.8 ms at 115200 baud), pty, host;
- host latency: from the frame's arrival on the host to its command leaving (/float/timing);
- jitter: the host's period between samples minus 20 ms (/float/timing);
- missed deadlines (host latency over one period), missing samples (and the longest run of
  them: about 20 ms each plus the 40 ms before the first), bad and lost frames.

The float configuration sets `link_timeout_s: 1.0` (default 0.2 s): on a shared virtual
machine the emulator itself stalls for a few hundred milliseconds now and then, which would
otherwise abort the mission and end the measurement.

A real Uno adds its USB serial bridge (ATmega16U2) both ways, which this does not model.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from profiler.log import read_log  # noqa: E402
from profiler.flight.timing import percentile  # noqa: E402
from sim import hil  # noqa: E402
from stamp import document, read_results, stamp, write_table  # noqa: E402

MISSION = """\
name: link-latency
controller: pid
limits: {max_depth_m: 4.5, max_duration_s: 1200}
segments:
  - hold: {depth_m: 1.0, duration_s: 120}
  - hold: {depth_m: 2.0, duration_s: 120}
  - hold: {depth_m: 3.0, duration_s: 120}
  - hold: {depth_m: 1.5, duration_s: 120}
  - hold: {depth_m: 2.5, duration_s: 100}
  - surface: {}
"""


def stats_ms(values: list[float]) -> dict:
    if not values:
        return {"n": 0}
    return {"n": len(values), "p50": round(percentile(values, 0.5) * 1e3, 3),
            "p99": round(percentile(values, 0.99) * 1e3, 3), "max": round(max(values) * 1e3, 3),
            "mean": round(sum(values) / len(values) * 1e3, 3)}


def longest_missing_run(timing: list[dict]) -> int:
    run = best = 0
    for t in timing:
        run = run + 1 if t["missing"] else 0
        best = max(best, run)
    return best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=1.0, help="emulator speed, x real time (default 1)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "link_latency.json"))
    ap.add_argument("--mission", help="another mission file (default: the 10-minute pool holds)")
    ap.add_argument("--nice", type=int, default=0,
                    help="niceness increment for the emulator and the host (e.g. -10, as root, to shield "
                         "them from other jobs on a shared machine; on the float, give profiler run a "
                         "real-time priority)")
    ap.add_argument("--table", action="store_true", help="only write the Markdown again from the JSON (--out)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.table:
        print(write_table(out, markdown(read_results(out))))
        return 0
    if args.nice:
        os.nice(args.nice)  # inherited by the harness and the host process
    head = stamp()
    hil.build()
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        mission = Path(args.mission) if args.mission else tmp / "mission.yaml"
        if not args.mission:
            mission.write_text(MISSION)
        config = tmp / "float.yaml"
        # the executive aborts after 0.2 s without a depth reading; on a shared (virtual)
        # machine the emulator itself stalls for up to a few hundred ms now and then, which
        # would end the measurement: ride it out (the stalls are counted as missing samples)
        config.write_text("link_timeout_s: 1.0\n")
        log = tmp / "run.mcap"
        wall0 = time.monotonic()
        with hil.HilRig(seed=1, speed=args.speed, link=tmp / "ttyUNO", stderr_path=tmp / "hil.err") as rig:
            host = subprocess.run([sys.executable, "-m", "profiler.cli", "run", str(mission), "--port", rig.port,
                                   "--config", str(config), "--log", str(log), "--quiet", "--yes"],
                                  cwd=ROOT, capture_output=True, text=True)
            avr_s = rig.t_s
        wall_s = time.monotonic() - wall0
        contents = read_log(log)
    if host.returncode != 0:
        print(host.stdout + host.stderr, file=sys.stderr)
    result = {
        "what": "profiler run --hal serial against the firmware in simavr (benchmarks/link_latency.py)",
        "command": " ".join(["python", "benchmarks/link_latency.py"] + (argv if argv is not None else sys.argv[1:])),
        **head,
        "exit_status": host.returncode,
        "emulator_speed": args.speed,
        "nice": args.nice,
        **figures(contents, avr_s, wall_s),
        "machine": f"{platform.system()} {platform.release()} {platform.machine()}, {os.cpu_count()} CPUs, "
                   f"Python {platform.python_version()}",
        "load_average_before_after": [round(load_before[0], 2), round(os.getloadavg()[0], 2)],
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))
    write_table(out, markdown(result))
    return 0 if host.returncode == 0 else 1


def figures(contents, avr_s: float, wall_s: float) -> dict:
    """The run's figures, read back from its log: latencies, jitter, missing samples, frames."""
    states = contents.topic("/float/state")
    timing = contents.topic("/float/timing")
    links = contents.topic("/float/link")
    last = links[-1] if links else {}
    loop = [m["loop_latency_s"] for m in links if m.get("loop_latency_s") is not None]
    host_lat = [t["latency_s"] for t in timing]
    jitter = [abs(t["jitter_s"]) for t in timing if t.get("jitter_s") is not None]
    periods = [t["period_s"] for t in timing if t.get("period_s") is not None]
    return {
        "mission_s": round(states[-1]["t_s"], 2) if states else None,
        "avr_s": round(avr_s, 2),
        "wall_s": round(wall_s, 1),
        "ticks": len(states),
        "board_loop_latency_ms": stats_ms(loop),
        "host_latency_ms": stats_ms(host_lat),
        "host_compute_ms": stats_ms([t["compute_s"] for t in timing]),
        "jitter_abs_ms": stats_ms(jitter),
        "period_ms": stats_ms(periods),
        "missed_deadlines": sum(1 for t in timing if t["missed"]),
        "missing_samples": sum(1 for t in timing if t["missing"]),
        "longest_silence_ms": round(longest_missing_run(timing) * 20 + 40, 1) if timing else None,
        "frames_ok": last.get("frames_ok"), "frames_bad": last.get("frames_bad"),
        "frames_lost": last.get("frames_lost"), "frames_late": last.get("frames_late"),
        "board_rejected": last.get("remote_bad"), "watchdog_trips": last.get("watchdog_trips"),
    }


def _row(label: str, s: dict) -> str:
    if not s.get("n"):
        return f"| {label} | - | - | - |"
    return f"| {label} | {s['p50']:#.3g} ms | {s['p99']:#.3g} ms | {s['max']:#.3g} ms |"


def markdown(r: dict) -> str:
    """benchmarks/results/link_latency.md (docs/on-the-float.md's table), from the results alone."""
    loop = r["board_loop_latency_ms"]
    lines = [f"| over {r['mission_s']:.0f} s, {r['ticks']} ticks | p50 | p99 | max |", "|---|---|---|---|",
             _row(f"loop latency, board-measured: telemetry sent to its command received ({loop.get('n', 0)} "
                  "samples, one a second)", loop),
             _row("host latency: the frame's arrival to its command leaving", r["host_latency_ms"]),
             _row("loop jitter: \\|period - 20 ms\\| between the samples the brain gets", r["jitter_abs_ms"])]
    text = (f"{r['missed_deadlines']} missed deadlines (a command later than one period after its sample), "
            f"{r['frames_bad']} corrupted and {r['frames_lost']} lost frames, {r['missing_samples']} missing "
            f"samples (the longest gap about {r['longest_silence_ms']:g} ms), {r['board_rejected']} frames the "
            f"board rejected, {r['watchdog_trips']} watchdog trips; exit status {r['exit_status']}. "
            f"Emulator at {r['emulator_speed']:g}x real time, niceness {r['nice']:+d}; {r['machine']}, load "
            f"average {r['load_average_before_after'][0]} before, {r['load_average_before_after'][1]} after.")
    return document("Link latency and loop jitter", r, r["what"] + ":", "\n".join(lines), text)

if __name__ == "__main__":
    sys.exit(main())

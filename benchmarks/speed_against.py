"""Speed against an earlier commit, in the same run: "benchmarks/speed.py must not get slower"
needs both trees measured side by side, as this shared machine's speed changes from minute to
minute by more than the differences looked for.

The earlier commit is checked out in a temporary git worktree; then, for ROUNDS rounds, each
tree (in turn, the order alternating) gives
- the median cost of `Brain.tick` over missions/hour.yaml (its own benchmarks/speed.py's
  `tick_costs`, the default controller), and
- the wall time of `profiler simulate missions/hour.yaml` as a subprocess (the whole process:
  start-up, planning, plant, brain, the log written by its second process),
each in a fresh process with the tree first on its path. Reported: the median and the range of
each, and the ratio of the medians (this tree / the earlier one).

    python benchmarks/speed_against.py REV [--rounds 6]   # writes results/speed_against.json, .md
    python benchmarks/speed_against.py --table            # the .md again from the .json
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from stamp import document, read_results, stamp, write_table

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).parent / "results" / "speed_against.json"
MISSION = "missions/hour.yaml"
# run inside a tree: its own speed.py's tick_costs, the median tick in µs on stdout
TICK = ("import sys; sys.path.insert(0, 'benchmarks'); import speed; "
        "print(speed.tick_costs(None)['median_us'])")


def _env(tree: Path) -> dict:
    return {**os.environ, "PYTHONPATH": str(tree)}


def tick_us(tree: Path) -> float:
    """The median tick of `tree`'s code, µs."""
    r = subprocess.run([sys.executable, "-c", TICK], cwd=tree, env=_env(tree), capture_output=True,
                       text=True, check=True)
    return float(r.stdout.strip().splitlines()[-1])


def simulate_s(tree: Path, log: Path) -> float:
    """The wall time of `profiler simulate missions/hour.yaml` on `tree`'s code, s."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "profiler.cli", "simulate", MISSION, "--log", str(log)],
                   cwd=tree, env=_env(tree), capture_output=True, text=True, check=True)
    return time.perf_counter() - t0


def measure(trees: dict[str, Path], rounds: int) -> dict[str, dict[str, list[float]]]:
    """Each tree's tick medians and simulate wall times, the trees taken in turn."""
    out = {name: {"tick_us": [], "simulate_s": []} for name in trees}
    names = list(trees)
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(rounds):
            for name in (names if k % 2 == 0 else names[::-1]):
                tree = trees[name]
                out[name]["tick_us"].append(tick_us(tree))
                out[name]["simulate_s"].append(round(simulate_s(tree, Path(tmp) / f"{name}-{k}.mcap"), 3))
                print(f"round {k + 1}/{rounds} {name}: tick {out[name]['tick_us'][-1]} µs, "
                      f"simulate {out[name]['simulate_s'][-1]} s", flush=True)
    return out


def summary(samples: dict[str, list[float]]) -> dict:
    return {key: {"median": round(statistics.median(v), 3), "min": min(v), "max": max(v)}
            for key, v in samples.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rev", nargs="?", help="the earlier commit to compare this tree with")
    ap.add_argument("--rounds", type=int, default=6, help="rounds of both trees (default 6)")
    ap.add_argument("--table", action="store_true", help="only write the .md again from the .json (runs nothing)")
    args = ap.parse_args(argv)
    if args.table:
        write_table(OUT, markdown(read_results(OUT)))
        return 0
    if not args.rev:
        ap.error("give the earlier commit (REV), or --table")
    against = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", args.rev], capture_output=True,
                             text=True, check=True).stdout.strip()
    results = {"command": f"python benchmarks/speed_against.py {args.rev} --rounds {args.rounds}",
               **stamp(), "against": against, "rounds": args.rounds}
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "against"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(old), against],
                       capture_output=True, check=True)
        try:
            samples = measure({"this": ROOT, "against": old}, args.rounds)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(old)], capture_output=True)
    results["samples"] = samples
    results["summary"] = {name: summary(s) for name, s in samples.items()}
    OUT.write_text(json.dumps(results, indent=2) + "\n")
    print(markdown(results))
    write_table(OUT, markdown(results))
    return 0


def markdown(results: dict) -> str:
    s = results["summary"]
    rows = ["| what | this tree | " + f"{results['against']} | this / {results['against']} |", "|---|---|---|---|"]
    for key, label, unit in (("tick_us", "`Brain.tick`, median over missions/hour.yaml", "µs"),
                             ("simulate_s", "`profiler simulate missions/hour.yaml`, wall", "s")):
        a, b = s["this"][key], s["against"][key]
        rows.append(f"| {label} | {a['median']} {unit} ({a['min']}-{a['max']}) | "
                    f"{b['median']} {unit} ({b['min']}-{b['max']}) | {a['median'] / b['median']:.3f} |")
    return document("Speed against an earlier commit", results,
                    f"{results['rounds']} rounds, the two trees in turn (medians, range in brackets):",
                    "\n".join(rows))


if __name__ == "__main__":
    sys.exit(main())

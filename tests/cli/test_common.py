"""What the commands share (profiler.cli.common): a stop request acknowledged once, the seed's
range, the exit status of a flight, the problems reported with their places."""
from __future__ import annotations

import argparse
import io

import pytest

from common.errors import InputError, Problem
from profiler.cli.common import check_seed, hal_kind, report_problems
from tests.helpers import ROOT, cli


def test_the_first_stop_request_is_acknowledged_once(capsys):
    from profiler.cli import common

    stops: list[str] = []
    ask = common.acknowledging(stops, "surfacing")
    assert ask() is None and capsys.readouterr().err == ""
    stops.append("stopped by SIGINT")
    assert ask() == ask() == "stopped by SIGINT"
    assert capsys.readouterr().err.count("profiler: stopped by SIGINT: aborting the mission: surfacing") == 1


@pytest.mark.parametrize("command", [["simulate", "M"], ["run", "M", "--hal", "sim"],
                                     ["calibrate", "--hal", "sim"]])
def test_a_negative_seed_is_bad_input(tmp_path, capsys, command):
    args = [ROOT / "missions/cycle.yaml" if a == "M" else a for a in command]
    code, _, err = cli(capsys, *args, "--seed", "-1", "--log", tmp_path / "x.mcap")
    assert code == 2 and "--seed -1: must be a whole number from 0" in err and "Traceback" not in err


def test_problems_are_reported_one_a_line_with_their_places():
    out = io.StringIO()
    report_problems(InputError([Problem("bad depth", "m.yaml", 3, 7), Problem("no such file", "x.yaml")]), out)
    assert out.getvalue() == "m.yaml:3:7: bad depth\nx.yaml: no such file\n"


def test_the_seed_and_the_hal_of_a_command():
    for seed in (0, 2 ** 63 - 1):
        check_seed(argparse.Namespace(seed=seed))
    for seed in (-1, 2 ** 63):
        with pytest.raises(InputError, match=f"--seed {seed}: must be a whole number"):
            check_seed(argparse.Namespace(seed=seed))
    check_seed(argparse.Namespace())  # a command without a seed
    assert hal_kind(argparse.Namespace(hal=None, plant=None, port=None)) == "serial"
    assert hal_kind(argparse.Namespace(hal=None, plant="p.yaml", port=None)) == "sim"

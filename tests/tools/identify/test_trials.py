"""The trials in a log (profiler.tools.identify.trials): a log written before the trial field still
identifies."""
from __future__ import annotations

import numpy as np
import pytest

from profiler.log import LogContents
from profiler.tools import identify as ident
from profiler.tools.identify.trials import ACTUATOR, Trial, parse_reason


def test_a_log_written_before_the_trial_field_still_identifies(tmp_path):
    """Without the `trial` field (older logs), the marks' reasons say the same."""
    states = [{"t_s": k * 0.02, "voltage_v": 0.0, "piston_mm": 0.0, "depth_m": 1.0} for k in range(151)]
    start = {"t_s": 0.0, "kind": "trial_start", "from_state": "piston_step", "to_state": "piston_step",
             "segment": 0, "reason": "piston_step trial 3: step_mm=-9 from_mm=+0.5 to_mm=-8.5 "
                                     "stop_depth_m=4 surface_stop_m=0.5 rest_s=2"}
    end = {**start, "t_s": 3.0, "kind": "trial_end",
           "reason": "piston_step trial 3: deeper than 4 m after 3.00 s; outcome=stop_depth"}
    for marks in ({}, {"trial": None}):   # absent, or null
        contents = LogContents(str(tmp_path / "old.mcap"), messages={
            "/float/state": states, "/mission/event": [{**start, **marks}, {**end, **marks}]})
        trial, = ident.find_trials(contents).trials
        assert trial.number == 3 and trial.params["from_mm"] == 0.5 and trial.params["to_mm"] == -8.5
        aborted = {**end, "reason": "piston_step trial 3: aborted: x; outcome=aborted", **marks}
        contents.messages["/mission/event"] = [{**start, **marks}, aborted]
        found = ident.find_trials(contents)
        assert not found.trials and "aborted" in found.left_out[0].message


def test_a_reasons_numbers_are_read_by_name():
    assert parse_reason("actuator_step trial 2: u=+2.5 from_mm=-20 tau=1.5e-2; outcome=done") == {
        "u": 2.5, "from_mm": -20.0, "tau": 0.015}
    assert parse_reason("no numbers here") == {}


def test_a_trial_names_itself_and_cuts_all_its_columns():
    t = np.arange(5) * 0.02
    trial = Trial("a.mcap", 3, 1, ACTUATOR, "u = +2.5 V from -20 mm", {}, t, t * 0, t * 10, t * 0 + 1,
                  true_piston_mm=t * 10)
    assert trial.name == "trial 3 (u = +2.5 V from -20 mm, segment 1)" and trial.period_s == pytest.approx(0.02)
    cut = trial.cut(2)
    assert len(cut.t_s) == len(cut.piston_mm) == len(cut.true_piston_mm) == 2 and cut.true_depth_m is None

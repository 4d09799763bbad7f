"""A log's topics as CSV files (profiler.tools.export): they round trip."""
from __future__ import annotations

import csv

from profiler.cli import main
from profiler.log import FLOAT_STATE, MISSION_EVENT, SIM_TRUTH, read_log
from profiler.tools.export import csv_name


def test_csv_round_trips(run, tmp_path, capsys):
    log, _ = run
    assert main(["export", str(log), "--csv", str(tmp_path / "csv")]) == 0
    contents = read_log(log)
    for topic in (FLOAT_STATE, SIM_TRUTH, MISSION_EVENT):
        schema = contents.schemas[topic]["properties"]
        with open(tmp_path / "csv" / csv_name(topic), newline="") as f:
            rows = list(csv.DictReader(f))
        assert len(rows) == len(contents.topic(topic))

        def value(name: str, text: str) -> object:
            kind = schema[name]["type"]
            kinds = kind if isinstance(kind, list) else [kind]
            if text == "" and "null" in kinds:
                return None
            if "boolean" in kinds:
                return {"true": True, "false": False}[text]
            if "integer" in kinds:
                return int(text)
            return float(text) if "number" in kinds else text

        for row, msg, ns in zip(rows, contents.topic(topic), contents.log_times_ns[topic]):
            assert int(row.pop("log_time_ns")) == ns
            assert {k: value(k, v) for k, v in row.items()} == msg
    # the dropout's null readings survive as empty cells
    assert any(s["depth_m"] is None for s in contents.topic(FLOAT_STATE))

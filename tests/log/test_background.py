"""The log written by a child process (profiler.log.background): the same bytes as a RunLog,
errors carried back (a killed loop: tests/log/test_writer.py, beside RunLog's)."""
from __future__ import annotations

import math
import os
import signal
import zlib
from pathlib import Path

import pytest
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.records import Chunk

import profiler.log as log_module
from hal.types import Truth
from profiler.log.background import BackgroundLog, open_log
from profiler.log.errors import LogError
from profiler.brain import Brain
from profiler.brain.config import FloatConfig
from profiler.log.reader import read_log
from profiler.log.topics import FLOAT_STATE
from profiler.log.writer import RunLog
from profiler.brain.mission import parse_mission
from profiler.brain.records import MissionEvent, Tick
from common.yamlfile import parse
from profiler.flight.runner import fly
from profiler.log.sink import NullSink
from sim import PlantConfig, SimHal

HAS_FORK = "fork" in __import__("multiprocessing").get_all_start_methods()
needs_fork = pytest.mark.skipif(not HAS_FORK, reason="needs fork")

MISSION = ("name: bg\nlimits: {max_depth_m: 4.0}\nsegments:\n  - dive: {depth_m: 1.5}\n"
           "  - hold: {duration_s: 20}\n  - surface: {}\n")


def feed(log, ticks: int = 400) -> None:
    """Everything a log is given in a run: metadata, attachments, states with nulls and
    non-finite numbers, truths, events (each flushes), across several flush periods."""
    log.metadata("run", {"seed": "5"})
    log.attach("mission.yaml", "name: bg\n")
    for k in range(ticks):
        t = k * 0.02
        depth = None if k % 97 == 5 else 1.0 + math.sin(0.01 * k)
        est = math.nan if k == 123 else 1.0 + 0.9 * math.sin(0.01 * k)
        log.tick(Tick(t_s=t, depth_m=depth, piston_mm=1.8 + k / 1e3, depth_est_m=est,
                      velocity_est_m_s=0.01 * math.cos(k), piston_est_mm=1.8, piston_ref_mm=2.0,
                      voltage_v=3.0 * math.sin(k), target_depth_m=None if k < 50 else 1.5,
                      reference_depth_m=1.4, integrator_mm=1.8, p_mm=0.1, d_mm=0.01,
                      state="dive" if k < 200 else "hold", segment=None if k < 10 else 0,
                      saturated=k % 3 == 0),
                 Truth(t, 1.0 + math.sin(0.01 * k), 0.01, 1.8 + k / 1e3, 1.83))
        if k % 150 == 149:
            log.event(MissionEvent(t, "segment_done", "dive", "hold", f"settled \"{k}\"", 0,
                                   {"number": k, "outcome": "x"} if k == 149 else None))


@needs_fork
def test_the_same_bytes_as_a_run_log(tmp_path: Path):
    with RunLog(tmp_path / "inline.mcap", simulated=True) as log:
        feed(log)
    with BackgroundLog(tmp_path / "background.mcap", simulated=True) as log:
        feed(log)
    assert (tmp_path / "background.mcap").read_bytes() == (tmp_path / "inline.mcap").read_bytes()


@needs_fork
def test_a_simulated_run_gives_the_same_log_and_metrics_either_way(tmp_path: Path):
    outcomes = []
    for name, background in (("inline", False), ("background", True)):
        config = FloatConfig()
        brain = Brain(parse_mission(parse(MISSION), config), config)
        with SimHal(PlantConfig(), seed=3) as hal, \
                open_log(tmp_path / f"{name}.mcap", simulated=True, background=background) as log:
            assert isinstance(log, BackgroundLog) == background
            outcomes.append(fly(hal, brain, log))
    assert (tmp_path / "inline.mcap").read_bytes() == (tmp_path / "background.mcap").read_bytes()
    inline, background = outcomes
    assert inline.completed and background.completed
    assert [s.as_dict() for s in inline.segments] == [s.as_dict() for s in background.segments]
    assert len(inline.segments) == 3


def test_a_chunk_record_is_the_one_mcap_writes():
    raw = b"some message records " * 50
    compressed = zstandard.ZstdCompressor(level=3).compress(raw)
    b = RecordBuilder()
    Chunk(compression="zstd", data=compressed, message_start_time=7, message_end_time=2 ** 40,
          uncompressed_crc=zlib.crc32(raw), uncompressed_size=len(raw)).write(b)
    ours = log_module._ZSTD_CHUNK_HEAD(log_module.Opcode.CHUNK, 44 + len(compressed), 7, 2 ** 40,
                                       len(raw), zlib.crc32(raw), 4, b"zstd", len(compressed))
    assert ours + compressed == b.end()


@needs_fork
def test_an_error_in_the_writer_is_raised_in_the_loop(tmp_path: Path):
    log = BackgroundLog(tmp_path / "bad.mcap", simulated=True)
    log.tick(Tick(t_s=-1.0, depth_m=1.0, piston_mm=1.8, depth_est_m=1.0, velocity_est_m_s=0.0,
                  piston_est_mm=1.8, piston_ref_mm=2.0, voltage_v=3.0, target_depth_m=1.5,
                  reference_depth_m=1.4, integrator_mm=1.8, p_mm=0.1, d_mm=0.0, state="hold",
                  segment=0, saturated=False))
    with pytest.raises(LogError, match="t_s must be >= 0"):
        log.close()
    log.close()  # idempotent, even after a failure
    assert read_log(tmp_path / "bad.mcap").message_count == 0


@needs_fork
def test_writing_after_close_is_refused(tmp_path: Path):
    log = BackgroundLog(tmp_path / "closed.mcap", simulated=True)
    log.close()
    with pytest.raises(ValueError, match="closed"):
        log.event(MissionEvent(0.0, "start", "idle", "dive", "", None))


def test_an_unwritable_path_is_an_input_error_before_any_fork(tmp_path: Path):
    from common.errors import InputError
    with pytest.raises(InputError, match="cannot write the log"):
        BackgroundLog(tmp_path / "no" / "such" / "dir" / "x.mcap", simulated=True)


def test_records_built_every_tick_have_all_their_fields():
    """hal.types.make_record skips the NamedTuple constructor's count of fields: check it
    here on every record a simulated tick makes, through every branch of a mission."""
    from hal.types import Sample
    from profiler.brain.tick import Command
    from profiler.brain.executive import Decision, ExecutiveInput
    from profiler.brain.tracking import TrackingTerms
    from sim.state import PlantState

    config = FloatConfig()
    brain = Brain(parse_mission(parse(MISSION), config), config)
    seen: dict[type, int] = {}
    decide, track = brain.executive.step, brain._tracking.step

    def spy(f):
        def wrapped(*args):
            record = f(*args)
            seen[type(record)] = len(record)
            return record
        return wrapped
    def spy_input(f):
        def wrapped(now):
            seen[type(now)] = len(now)
            return f(now)
        return wrapped
    brain.executive.step = spy_input(spy(decide))
    brain._tracking.step = spy(track)
    for name in ("_trial_command", "_full_buoyancy_command", "_command"):
        setattr(brain, name, spy(getattr(brain, name)))
    with SimHal(PlantConfig(), seed=1) as hal:
        hal._plant.step = spy(hal._plant.step)
        hal.read = spy(hal.read)  # the samples the runner hands the brain (SimHal's clock starts at 0)

        def record(tick):
            for record in (tick, hal.truth()):
                seen[type(record)] = len(record)
        fly(hal, brain, NullSink(), on_tick=record)
    for cls in (Sample, Tick, Truth, ExecutiveInput, Decision, TrackingTerms, Command, PlantState):
        assert seen[cls] == len(cls._fields), cls


@needs_fork
def test_a_writer_that_dies_is_a_log_error_and_what_it_wrote_stays(tmp_path: Path):
    path = tmp_path / "writer-killed.mcap"
    log = BackgroundLog(path, simulated=True)
    feed(log, ticks=200)  # 4 s
    log.sync()  # a round trip: the writer has made every call so far
    os.kill(log._process.pid, signal.SIGKILL)
    log._process.join()
    with pytest.raises(LogError, match="killed by signal 9"):
        feed(log, ticks=200)
    log.close()  # nothing more to do, and no error twice
    contents = read_log(path, check=False)  # feed() logs non-finite numbers on purpose
    # flushed every 0.5 s of log time: all but the last half second of the 4 s
    assert contents.truncated and 175 <= len(contents.topic(FLOAT_STATE)) <= 200

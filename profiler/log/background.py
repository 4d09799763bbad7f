"""A run log written by a child process, so that the tick loop does not wait for it.

Formatting JSON, compressing chunks and writing the file cost about as much per tick as the
brain itself. `BackgroundLog` is a sink (profiler.log.sink.Sink) that opens a
`profiler.log.RunLog` and forks: the child owns the file and writes exactly the records the
loop was given, in the same order, so the file is byte for byte the one the RunLog would have
written in the loop's own process. The loop only appends each record's values (by name, in
its table's order: plain numbers and strings) to a list and hands the list over once every
`handover_s` of log time (a second), and at once for an event, an attachment or metadata, so:

- a SIGKILL of the loop loses at most the last second of log (docs/design.md, Safety): the
  child sees the pipe close, hands everything it has to the OS and leaves the file without
  its summary (a truncated log, `read_log` reads every complete chunk), as a killed
  in-process RunLog would; a hand-over costs a pipe write, so it is not made every tick;
- SIGINT and SIGTERM are the loop's to handle (profiler.cli stops the mission and closes
  the log): the child ignores them and writes until it is told to close;
- an error in the child (a full disk, a value the log refuses) is raised in the loop as a
  `LogError` at the next hand-over or at `close()`.

Other sinks can ride in the child beside the writer (`beside`, `fetch_beside`): runner.fly
runs its metrics recorder there, off the tick loop.

Where fork does not exist (Windows), `open_log(..., background=True)` gives the RunLog
itself: the same file, written in the loop's process.
"""
from __future__ import annotations

import marshal
import multiprocessing
import os
import pickle
import signal
from collections import namedtuple
from multiprocessing.connection import Connection
from operator import itemgetter
from types import TracebackType
from typing import TYPE_CHECKING, Any

from hal.types import Truth, make_record
from profiler.brain.records import Tick
from profiler.log.errors import LogError
from profiler.log.topics import STATE, TRUTH
from profiler.log.writer import (
    EVENT_ROW,
    EVENT_VALUES,
    LINK_ROW,
    LINK_VALUES,
    TIMING_ROW,
    TIMING_VALUES,
    RunLog,
    disable,
)

if TYPE_CHECKING:
    from hal.types import LinkStatus
    from profiler.brain.records import LoopTiming, MissionEvent
    from profiler.log.sink import Sink

__all__ = ["BackgroundLog", "LogError", "open_log"]


# Calls the child makes on its RunLog, by the numbers the loop sends, with the records as
# their values: plain numbers and strings, which marshal carries. The records made every
# tick (a Tick, a Truth: named tuples) go whole, as all their values in their own fields'
# order, the cheapest copy there is (one C call); the child takes the writer's fields from
# them by name (found once), and gives the sinks beside it rows of the same field names. The
# others go as their tables' values (EVENT_VALUES etc.). _TICKS carries a run of ticks.
_TICKS, _EVENT, _TIMING, _LINK, _ATTACH, _METADATA = range(6)
_CLOSE, _SYNC, _BESIDE, _FETCH = -1, -2, -3, -4


def open_log(path: str | os.PathLike[str], *, simulated: bool, background: bool = False,
             **kwargs: Any) -> RunLog | BackgroundLog:
    """A RunLog, or with `background` (and fork available) a BackgroundLog of the same file."""
    if background and "fork" in multiprocessing.get_all_start_methods():
        return BackgroundLog(path, simulated=simulated, **kwargs)
    return RunLog(path, simulated=simulated, **kwargs)


class BackgroundLog:
    """RunLog's writing calls, carried out by a child process (see the module's text).

    Same constructor arguments as RunLog; opening errors (a path that cannot be written)
    are raised here, before the fork. Use as a context manager so that the child is told to
    close, and waited for, on every path.
    """

    def __init__(self, path: str | os.PathLike[str], *, simulated: bool, profile: str = "",
                 flush_period_s: float = 0.5, float_digits: int | None = 12,
                 handover_s: float = 1.0):
        if not handover_s > 0:
            raise ValueError(f"handover_s must be > 0, got {handover_s!r}")
        log = RunLog(path, simulated=simulated, profile=profile, flush_period_s=flush_period_s,
                     float_digits=float_digits)
        self.path = log.path
        self.simulated = simulated
        self._period_s = handover_s
        self._send_at_s = handover_s
        self._calls: list[tuple[int, Any]] = []
        self._ticks: list | None = None   # the run of ticks the last call in _calls carries
        self._closed = False
        ctx = multiprocessing.get_context("fork")
        self._conn, child_end = ctx.Pipe(duplex=True)
        self._process = ctx.Process(target=_serve, args=(log, child_end, self._conn),
                                    name="profiler-log", daemon=True)
        try:
            self._process.start()
        except BaseException:
            log.close()
            raise
        child_end.close()
        log.hand_over()  # the child has the file now; this process must not write to it

    def __enter__(self) -> BackgroundLog:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # -- the sink's calls (profiler.log.sink.Sink), as RunLog's ----------------------------------

    def tick(self, tick: Tick, truth: Truth | None = None) -> None:
        """RunLog.tick: consecutive ticks go over as one call."""
        t_s = tick.t_s
        if t_s >= self._send_at_s:
            # before this tick: its state and truth go over together, as a RunLog flushes
            self._send(t_s)
        ticks = self._ticks
        if ticks is None:
            ticks = self._ticks = []
            self._calls.append((_TICKS, (ticks,)))
        ticks.append((_whole(tick, _ALL), None if truth is None else _whole(truth, _ALL)))

    def timing(self, timing: LoopTiming) -> None:
        """RunLog.timing."""
        self._call(_TIMING, (TIMING_VALUES(timing),))

    def link(self, t_s: float, status: LinkStatus) -> None:
        """RunLog.link."""
        self._call(_LINK, (t_s, LINK_VALUES(status)))

    def event(self, event: MissionEvent) -> None:
        """RunLog.event: handed over at once, as the RunLog hands it to the OS at once."""
        self._call(_EVENT, (EVENT_VALUES(event),))
        self._send(event.t_s)

    def attach(self, name: str, text: str | bytes, media_type: str = "application/yaml") -> None:
        """RunLog.attach."""
        self._call(_ATTACH, (name, text, media_type))
        self._send()

    def metadata(self, name: str, values: dict[str, str]) -> None:
        """RunLog.metadata."""
        self._call(_METADATA, (name, dict(values)))
        self._send()

    def _call(self, op: int, args: tuple) -> None:
        self._calls.append((op, args))
        self._ticks = None  # the next tick starts a new run of ticks

    def beside(self, sink: Sink) -> None:
        """From now on hand every record to (a copy of) `sink` too, in the writer process:
        the tick loop does not spend its time on it (runner.fly runs its metrics recorder
        so). There the records are rows: named tuples of their tables' fields, which the
        sink reads by name as it would the records. `fetch_beside` brings the copies back."""
        self._call(_BESIDE, (sink,))

    def fetch_beside(self) -> list[Sink]:
        """Close the writer process's copies of the sinks given to `beside` and bring them
        back, after every record so far (LogError if the writer failed)."""
        self._call(_FETCH, ())
        return self._round_trip()

    def sync(self) -> None:
        """Wait until the writer has made every call so far (LogError if it failed)."""
        self._call(_SYNC, ())
        self._round_trip()

    def _round_trip(self) -> Any:
        self._send()
        try:
            reply = self._conn.recv()
        except EOFError:
            self._failed()
        if isinstance(reply, BaseException):
            self._release()
            raise reply
        return reply

    def abandon(self) -> None:
        """Give up a log that cannot be written (the child failed): wait for the child,
        raise nothing; from then on every call is taken and nothing written. Idempotent."""
        if not self._closed:
            try:
                self._release()
            except OSError:
                pass
        disable(self)

    def close(self) -> None:
        """Hand over what is left, let the child write the summary, wait for it (idempotent)."""
        if self._closed:
            return
        try:
            self._call(_CLOSE, ())
            self._send()
            try:
                reply = self._conn.recv()
            except EOFError:
                reply = LogError(str(self.path), "the writer process ended before closing the log")
            if reply is not None:
                raise reply
        finally:
            self._release()

    # -- the hand-over -----------------------------------------------------------------------

    def _send(self, t_s: float | None = None) -> None:
        """Hand the calls so far to the child; `t_s`: the log time of this hand-over (the
        next one is due `handover_s` later)."""
        if self._closed:
            raise ValueError(f"{self.path}: the log is closed")
        if t_s is not None:
            self._send_at_s = t_s + self._period_s
        calls, self._calls, self._ticks = self._calls, [], None
        # No poll for a failure here (a syscall each time): a child that failed has said why
        # and closed the pipe, so this write fails and _failed reads the reason.
        try:
            self._conn.send_bytes(_encode(calls))
        except (BrokenPipeError, ConnectionResetError):
            self._failed()

    def _failed(self) -> None:
        """The child is gone: raise what it said, or that it ended."""
        try:
            reply = self._conn.recv() if self._conn.poll() else None
        except (EOFError, OSError):  # gone without a word (killed): its end was reset
            reply = None
        self._release()
        if isinstance(reply, BaseException):
            raise reply
        code = self._process.exitcode
        raise LogError(str(self.path), "the writer process ended" +
                       (f" (killed by signal {-code})" if code is not None and code < 0 else ""))

    def _release(self) -> None:
        self._closed = True
        self._conn.close()
        self._process.join()


def _encode(calls: list[tuple[int, tuple]]) -> bytes:
    """The calls as bytes: marshal (exact floats, and several times cheaper than
    Connection.send's pickling) for the usual plain values, pickle for anything else (a
    sink for `beside`, a numpy number)."""
    try:
        return b"m" + marshal.dumps(calls)
    except ValueError:
        return b"p" + pickle.dumps(calls, pickle.HIGHEST_PROTOCOL)


def _decode(data: bytes) -> list[tuple[int, tuple]]:
    return marshal.loads(data[1:]) if data[:1] == b"m" else pickle.loads(data[1:])


#: a record made every tick, whole: all its values in its fields' order (it refuses slicing)
_whole, _ALL = tuple.__getitem__, slice(None)


class _Writer:
    """The child's side: the records the loop sends, written on the log and handed to the
    sinks beside it (BackgroundLog.beside), as rows of the records' fields, read by name."""

    def __init__(self, log: RunLog) -> None:
        self.log = log
        self.sinks: list[Sink] = []
        self._tick_row = namedtuple("TickRow", Tick._fields)  # type: ignore[misc]
        self._truth_row = namedtuple("TruthRow", Truth._fields)  # type: ignore[misc]
        # what the writer takes of a tick's values and a truth's (STATE_VALUES, TRUTH_VALUES),
        # found by name once: one C call each per tick
        self._state_values = itemgetter(*(Tick._fields.index(f.source or f.name) for f in STATE.fields))
        self._truth_values = itemgetter(*(Truth._fields.index(f.name) for f in TRUTH.fields if f.name != "t_s"))
        self.calls = (self.ticks, log.write_event, log.write_timing, log.write_link, log.attach,
                      log.metadata)

    def ticks(self, ticks: list[tuple[tuple, tuple | None]]) -> None:
        state_values, truth_values = self._state_values, self._truth_values
        self.log.write_ticks([(state_values(tick), None if truth is None else truth_values(truth))
                              for tick, truth in ticks])
        if self.sinks:
            tick_row, truth_row = self._tick_row, self._truth_row
            rows = [(make_record(tick_row, tick), None if truth is None else make_record(truth_row, truth))
                    for tick, truth in ticks]
            for sink in self.sinks:
                for tick, truth in rows:
                    sink.tick(tick, truth)

    def feed(self, op: int, args: tuple) -> None:
        """The sinks beside the log get the record of a call but a tick's (`ticks` gives those)."""
        if op == _EVENT:
            event = make_record(EVENT_ROW, args[0])
            for sink in self.sinks:
                sink.event(event)  # type: ignore[arg-type]
        elif op == _TIMING:
            timing = make_record(TIMING_ROW, args[0])
            for sink in self.sinks:
                sink.timing(timing)  # type: ignore[arg-type]
        elif op == _LINK:
            status = make_record(LINK_ROW, args[1])
            for sink in self.sinks:
                sink.link(args[0], status)  # type: ignore[arg-type]


def _serve(log: RunLog, conn: Connection, parent_end: Connection) -> None:
    """The child: make the loop's calls on `log` until told to close, or the loop is gone."""
    parent_end.close()  # else the pipe never reads as closed when the loop dies
    # Stopping is the loop's decision (it closes the log): a Ctrl-C at the terminal, or a
    # SIGTERM to the process group, must not cut the writer short.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    writer = _Writer(log)
    calls, beside = writer.calls, writer
    try:
        while True:
            try:
                batch = _decode(conn.recv_bytes())
            except EOFError:
                log.hand_to_os()  # the loop died: keep everything, no summary (truncated)
                return
            for op, args in batch:
                if op >= 0:
                    calls[op](*args)
                    if beside.sinks and op != _TICKS:
                        beside.feed(op, args)
                elif op == _BESIDE:
                    beside.sinks.append(args[0])
                elif op == _FETCH:
                    for sink in beside.sinks:
                        sink.close()
                    conn.send(beside.sinks)
                elif op == _SYNC:
                    conn.send(None)
                else:  # _CLOSE
                    log.close()
                    conn.send(None)
                    return
    except BaseException as e:  # noqa: BLE001 - every failure goes back to the loop
        log.abandon()
        error = e if isinstance(e, LogError) else LogError(str(log.path), f"{type(e).__name__}: {e}")
        try:
            pickle.dumps(error)
            conn.send(error)
        except Exception:  # noqa: BLE001 - the loop sees the pipe close instead
            pass

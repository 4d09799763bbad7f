"""A run log written by a child process, so that the tick loop does not wait for it.

Formatting JSON, compressing chunks and writing the file cost about as much per tick as the
brain itself. `BackgroundLog` opens a `profiler.log.RunLog` and forks: the child
owns the file and makes exactly the calls the loop made, in the same order, so the file is
byte for byte the one the RunLog would have written in the loop's own process. The loop only
appends each call to a list and hands the list over once every `handover_s` of log time (a
second), and at once for an event, an attachment or metadata, so:

- a SIGKILL of the loop loses at most the last second of log (docs/design.md, Safety): the
  child sees the pipe close, hands everything it has to the OS and leaves the file without
  its summary (a truncated log, `read_log` reads every complete chunk), as a killed
  in-process RunLog would; a hand-over costs a pipe write, so it is not made every tick;
- SIGINT and SIGTERM are the loop's to handle (profiler.cli stops the mission and closes
  the log): the child ignores them and writes until it is told to close;
- an error in the child (a full disk, a value the log refuses) is raised in the loop as a
  `LogError` at the next hand-over or at `close()`.

Where fork does not exist (Windows), `open_log(..., background=True)` gives the RunLog
itself: the same file, written in the loop's process.
"""
from __future__ import annotations

import marshal
import multiprocessing
import os
import pickle
import signal
from multiprocessing.connection import Connection
from types import TracebackType
from typing import Any

from profiler.log.errors import LogError
from profiler.log.writer import RunLog, disable
from profiler.metrics import MetricsRecorder, SegmentReport

__all__ = ["BackgroundLog", "LogError", "open_log"]


# Calls the child makes on its RunLog, by the numbers the loop sends. _TICKS carries
# (state's fields, truth's fields) pairs: a run of ticks in one call (RunLog.ticks).
_TICKS, _EVENT, _TIMING, _LINK, _ATTACH, _METADATA = range(6)
_CLOSE, _RECORD, _SEGMENTS = -1, -2, -3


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

    # -- RunLog's calls ----------------------------------------------------------------------

    def ticks(self, *ticks: tuple[tuple | None, tuple | None]) -> None:
        """RunLog.ticks: consecutive ticks go over as one call."""
        first = ticks[0][0]
        if first is not None and first[0] >= self._send_at_s:
            # before this tick: its state and truth go over together, as a RunLog flushes
            self._send(first[0])
        calls = self._calls
        if calls and calls[-1][0] == _TICKS:
            calls[-1][1].extend(ticks)
        else:
            calls.append((_TICKS, list(ticks)))

    def state(self, *args: Any) -> None:
        """RunLog.state."""
        self.ticks((args, None))

    def truth(self, *args: Any) -> None:
        """RunLog.truth."""
        self.ticks((None, args))

    def timing(self, *args: Any) -> None:
        """RunLog.timing."""
        self._calls.append((_TIMING, args))

    def link(self, *args: Any) -> None:
        """RunLog.link."""
        self._calls.append((_LINK, args))

    def event(self, *args: Any) -> None:
        """RunLog.event: handed over at once, as the RunLog hands it to the OS at once."""
        self._calls.append((_EVENT, args))
        self._send(args[0])

    def attach(self, *args: Any) -> None:
        """RunLog.attach."""
        self._calls.append((_ATTACH, args))
        self._send()

    def metadata(self, name: str, values: dict[str, str]) -> None:
        """RunLog.metadata."""
        self._calls.append((_METADATA, (name, dict(values))))
        self._send()

    def start_recording(self, recorder: MetricsRecorder) -> None:
        """Feed (a copy of) `recorder` with every call from now on, in the child, beside the
        writer: the tick loop does not spend time on metrics either (runner.fly)."""
        self._calls.append((_RECORD, (recorder,)))

    def segments(self) -> list[SegmentReport]:
        """The recorder's segments after every call so far (start_recording first)."""
        self._calls.append((_SEGMENTS, ()))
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
        self.segments = lambda: []  # type: ignore[method-assign]

    def close(self) -> None:
        """Hand over what is left, let the child write the summary, wait for it (idempotent)."""
        if self._closed:
            return
        try:
            self._calls.append((_CLOSE, ()))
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
        calls, self._calls = self._calls, []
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
    Connection.send's pickling) for the usual plain values, pickle for anything else (the
    metrics recorder, a numpy number)."""
    try:
        return b"m" + marshal.dumps(calls)
    except ValueError:
        return b"p" + pickle.dumps(calls, pickle.HIGHEST_PROTOCOL)


def _decode(data: bytes) -> list[tuple[int, tuple]]:
    return marshal.loads(data[1:]) if data[:1] == b"m" else pickle.loads(data[1:])


def _serve(log: RunLog, conn: Connection, parent_end: Connection) -> None:
    """The child: make the loop's calls on `log` until told to close, or the loop is gone."""
    parent_end.close()  # else the pipe never reads as closed when the loop dies
    # Stopping is the loop's decision (it closes the log): a Ctrl-C at the terminal, or a
    # SIGTERM to the process group, must not cut the writer short.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    calls = (log.ticks, log.event, log.timing, log.link, log.attach, log.metadata)
    recorder: MetricsRecorder | None = None
    recorded: tuple = ()  # the recorder's calls for the ops it reads (ticks, events)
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
                    if op < len(recorded):
                        recorded[op](*args)
                elif op == _RECORD:
                    recorder = args[0]
                    recorded = (recorder.ticks, recorder.event)
                elif op == _SEGMENTS:
                    conn.send(recorder.segments() if recorder is not None else [])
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

"""Writing a run log: `RunLog`, one MCAP file per run with JSON messages (profiler.log.topics).

Time: in simulation MCAP log_time = publish_time = round(t_s * 1e9) and nothing in the file
comes from the wall clock, so equal runs give byte-identical files. On the float both are
UTC nanoseconds at the write: the UTC time at open plus the monotonic clock since, so that an
NTP step of the system clock mid-run cannot make log_time go backwards.

A write that fails (a full disk, a file-size limit) raises LogError; the caller decides
what a lost log means (profiler.flight.runner: abort and surface) and `abandon()`s the log.

Crash safety: the file is chunked (zstd) and every chunk is handed to the OS once
`flush_period_s` of log time has passed since the last flush, and at every event, attachment
and metadata record, so a SIGKILL loses at most about `flush_period_s` of log.

Speed: the file is written by `McapFile` (profiler.log.mcap_file), whose per-message cost is
one struct.pack, and the JSON text comes from precompiled format strings, not dicts and
json.dumps; `write_ticks()` is the per-tick path in one call. `RunLog` is a sink
(profiler.log.sink.Sink): it takes the records of profiler.brain.records and writes their fields by
name, in their tables' order. `profiler simulate` runs all of it in
a second process (profiler.log.background), same bytes.
"""
from __future__ import annotations

import json
import os
from collections import namedtuple
import stat
import time
from collections.abc import Callable, Iterable
from operator import attrgetter
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

from common.errors import InputError, Problem
from profiler.log.errors import LogError, os_cause
from profiler.log.mcap_file import McapFile
from profiler.log.topics import EVENT, LINK, STATE, TIMING, TRUTH, TopicSpec, schema
from common.outfile import stat_or_none

if TYPE_CHECKING:
    from hal.types import LinkStatus, Truth
    from profiler.brain.records import LoopTiming, MissionEvent, Tick

__all__ = ["WRITING_CALLS", "RunLog", "check_log_path", "disable"]

# State and kind names are few; a bound keeps odd callers from growing the cache forever.
_STRING_CACHE_SIZE = 4096
# module-level so that tests can substitute the clocks (profiler.log passes them on here)
_wall_ns = time.time_ns
_monotonic_ns = time.monotonic_ns


def check_log_path(path: str | os.PathLike[str], create_folder: bool = True) -> None:
    """InputError unless a log can be written at `path`: its folder is created (or must
    exist); a directory, a device (/dev/full), a FIFO or a socket is refused, as is a file or
    folder that cannot be written. Called before anything moves."""
    path = Path(path)
    st = stat_or_none(path, "log")
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise InputError(Problem("the log is a directory", str(path)))
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise InputError(Problem("the log must be a regular file (this is a device, a FIFO or a "
                                 "socket)", str(path)))
    if not create_folder and not path.parent.is_dir():
        raise InputError(Problem("cannot write the log: no such folder", str(path)))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(Problem(f"cannot create the log's folder: {e.strerror or e}", str(path))) from None
    if not os.access(path.parent, os.W_OK) or (st is not None and not os.access(path, os.W_OK)):
        raise InputError(Problem("cannot write the log (permission denied)", str(path)))


def values_of(spec: TopicSpec, after_t_s: bool = False) -> Callable[[Any], tuple]:
    """A function that takes a record's values by name, in its table's order, in one call
    (those after t_s, for the records the log gives the tick's t_s)."""
    return attrgetter(*(f.source or f.name for f in spec.fields if not (after_t_s and f.name == "t_s")))


#: what the writer takes of each record: its values in its table's order
STATE_VALUES = values_of(STATE)
TRUTH_VALUES = values_of(TRUTH, after_t_s=True)   # logged at its tick's t_s
EVENT_VALUES = values_of(EVENT)
TIMING_VALUES = values_of(TIMING)
LINK_VALUES = values_of(LINK, after_t_s=True)     # logged at the t_s it is given


def row_of(spec: TopicSpec, after_t_s: bool = False) -> type:
    """A named tuple of a record's values (`values_of`), which reads by name as the record
    does (profiler.log.background hands such rows to the sinks beside its writer)."""
    title = spec.title.rsplit(".", 1)[-1]
    return namedtuple(f"{title}Row", [f.name for f in spec.fields if not (after_t_s and f.name == "t_s")])


# named as their classes are, so that they pickle
MissionEventRow = EVENT_ROW = row_of(EVENT)
LoopTimingRow = TIMING_ROW = row_of(TIMING)
LinkStatusRow = LINK_ROW = row_of(LINK, after_t_s=True)


class _Topic:
    """One topic's schema and its JSON templates, built from its field table.

    A record's values come in the table's order (`values_of`). The numbers open the object
    and are formatted in one `%` operation: exact fields with `%.17g` (always enough to
    round-trip a double), the others with `%.<digits>g`. `%g` takes anything float() takes,
    so no input can print as e.g. "True" or "np.float64(..)". `tail` holds the rest
    (strings, segment, flags, objects), each made text by its kind (`tail_texts`, compiled):
    `fast` is the whole object in one `%` when every number is finite, `slow` + `tail` the
    same with numbers formatted one by one.
    """

    def __init__(self, spec: TopicSpec, float_digits: int | None):
        topic, fields = spec.topic, spec.fields
        self.topic = topic
        self.schema_name = spec.title
        self.schema = schema(spec.title, spec.description, fields)
        numbers = [f for f in fields if f.kind == "number"]
        others = fields[len(numbers):]
        if any(f.kind == "number" for f in others):
            raise AssertionError(f"{topic}: numbers must come first")
        self.count = len(numbers)                  # how many of a record's values are numbers
        self.t_index = [f.name for f in fields].index("t_s")
        self.number_names = tuple(f.name for f in numbers)
        self.tail_texts = _tail_texts([f.kind for f in others]) if others else None  # none: /sim/truth
        self.specs = tuple("%.17g" if f.exact or float_digits is None else f"%.{float_digits}g"
                           for f in numbers)
        self.slow = "{" + ",".join(f"{json.dumps(f.name)}:%s" for f in numbers)
        self.tail = "".join(f",{json.dumps(f.name)}:%s" for f in others) + "}"
        self.fast = "{" + ",".join(f"{json.dumps(f.name)}:{spec}"
                                   for f, spec in zip(numbers, self.specs)) + self.tail
        self.channel_id = 0


class RunLog:
    """Writes one run's MCAP log; use as a context manager so it is closed on every path.

    Floats a replay needs (t_s, measured depth and piston) are written with 17 significant
    digits, so they round-trip exactly; the others with `float_digits` (12: a relative 1e-12,
    far below any sensor), cheaper to format than full-precision doubles; None writes every
    float exactly. Readers see the same values a repr would give (0.1 reads back as 0.1),
    though the text may be longer, and an integral value is written without a point, so it
    may read back as an int.
    """

    def __init__(self, path: str | os.PathLike[str], *, simulated: bool, profile: str = "",
                 flush_period_s: float = 0.5, float_digits: int | None = 12):
        if not flush_period_s > 0:
            raise ValueError(f"flush_period_s must be > 0, got {flush_period_s!r}")
        if float_digits is not None and not 1 <= float_digits <= 17:
            raise ValueError(f"float_digits must be 1..17 or None, got {float_digits!r}")
        self.path = Path(path)
        self.simulated = simulated
        self._flush_period_ns = round(flush_period_s * 1e9)
        self._strings: dict[object, str] = {}
        self._state_topic = _Topic(STATE, float_digits)
        self._truth_topic = _Topic(TRUTH, float_digits)
        self._event_topic = _Topic(EVENT, float_digits)
        self._timing_topic = _Topic(TIMING, float_digits)
        self._link_topic = _Topic(LINK, float_digits)
        self._closed = False
        check_log_path(self.path, create_folder=False)
        try:
            # Buffered: a flush hands the buffer to the OS, where it survives SIGKILL, and no
            # syscall is made per record in between.
            self._file = open(self.path, "wb")
        except OSError as e:
            raise InputError(Problem(f"cannot write the log: {e.strerror or e}",
                                     str(self.path))) from None
        try:
            self._writer = McapFile(self._file, profile, str(self.path))
            self._register(self._state_topic)
            self._register(self._event_topic)
            if simulated:
                self._register(self._truth_topic)
            self._writer.add_metadata("profiler.log", {
                "time": "sim: log_time = t_s * 1e9 ns" if simulated else
                        "utc: log_time = UTC ns at open + monotonic ns since",
                "format": "1"})
            self._writer.flush()
        except LogError as e:
            self._close_quietly()
            raise InputError(Problem(f"cannot write the log: {e.cause}", str(self.path))) from None
        except BaseException:
            self._close_quietly()
            raise
        self._add = self._writer.add_message
        self._utc_minus_monotonic_ns = 0 if simulated else _wall_ns() - _monotonic_ns()
        self._last_flush_ns = self._now_ns()

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def close(self) -> None:
        """Write the summary and close the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._add = _closed_add
        try:
            self._writer.finish()
        except BaseException:
            self._close_quietly()
            raise
        try:
            self._file.close()
        except OSError as e:
            raise LogError(str(self.path), os_cause(e)) from None

    def abandon(self) -> None:
        """Give up a log that cannot be written: close it without the summary, raising
        nothing (what reached the disk reads as a truncated log); from then on every call
        is taken and nothing written, so that whoever else holds the log goes on. Idempotent."""
        self._closed = True
        self._add = _closed_add
        self._close_quietly()
        disable(self)

    def _close_quietly(self) -> None:
        try:
            self._file.close()
        except OSError:  # the buffer could not be written either: it is lost
            pass

    def hand_over(self) -> None:
        """Give the file up to another process that now writes it (profiler.log.background):
        hand everything to the OS, then close this process's handle without writing the
        summary. The log is closed here."""
        try:
            self._writer.flush()
        finally:
            self._closed = True
            self._add = _closed_add
            self._close_quietly()

    def hand_to_os(self) -> None:
        """Hand everything written so far to the OS and close, without the summary: the file
        reads as truncated, as after a SIGKILL (the process that fed it has died)."""
        if self._closed:
            return
        self.hand_over()

    # -- the sink's calls (profiler.log.sink.Sink) ------------------------------------------------

    def tick(self, tick: Tick, truth: Truth | None = None) -> None:
        """Log one tick on /float/state and, in simulation, its truth on /sim/truth at the
        same t_s (None or a non-finite float is written as null)."""
        self.write_ticks(((STATE_VALUES(tick), None if truth is None else TRUTH_VALUES(truth)),))

    def write_ticks(self, ticks: Iterable[tuple[tuple, tuple | None]]) -> None:
        """Ticks as values: for each, the state's values (STATE_VALUES) and the truth's
        (TRUTH_VALUES) or None. The per-tick path of a simulation in one call
        (profiler.log.background sends ticks so)."""
        st, tt = self._state_topic, self._truth_topic
        text, put = self._text, self._put
        t_index = st.t_index
        for state, truth in ticks:
            t_s = state[t_index]
            put(st.channel_id, t_s, text(st, state).encode())
            if truth is not None:
                if not tt.channel_id:  # a float-time run on a simulated plant (run --hal sim)
                    self._register(tt)
                put(tt.channel_id, t_s, text(tt, (t_s, *truth)).encode())

    def timing(self, timing: LoopTiming) -> None:
        """Log one tick's real-time timing on /float/timing (registered on first use)."""
        self.write_timing(TIMING_VALUES(timing))

    def write_timing(self, values: tuple) -> None:
        """A timing as values (TIMING_VALUES)."""
        topic = self._timing_topic
        if not topic.channel_id:
            self._register(topic)
        self._put(topic.channel_id, values[topic.t_index], self._text(topic, values).encode())

    def link(self, t_s: float, status: LinkStatus) -> None:
        """Log a hal.types.LinkStatus on /float/link at `t_s` (registered on first use)."""
        self.write_link(t_s, LINK_VALUES(status))

    def write_link(self, t_s: float, values: tuple) -> None:
        """A link status as values (LINK_VALUES), at `t_s`."""
        topic = self._link_topic
        if not topic.channel_id:
            self._register(topic)
        self._put(topic.channel_id, t_s, self._text(topic, (t_s, *values)).encode())

    def event(self, event: MissionEvent) -> None:
        """Log a transition or fault on /mission/event and hand it to the OS at once."""
        self.write_event(EVENT_VALUES(event))

    def write_event(self, values: tuple) -> None:
        """An event as values (EVENT_VALUES)."""
        topic = self._event_topic
        ns = self._put(topic.channel_id, values[topic.t_index], self._text(topic, values).encode())
        self._flush(ns)

    def attach(self, name: str, text: str | bytes, media_type: str = "application/yaml") -> None:
        """Embed a file (mission, configuration, calibration, plant) as an MCAP attachment."""
        self._check_open()
        data = text.encode() if isinstance(text, str) else bytes(text)
        # no wall clock in a simulated file, so that equal runs give equal bytes
        ns = self._now_ns()
        self._writer.add_attachment(name, media_type, data, ns)
        self._flush(self._last_flush_ns)

    def metadata(self, name: str, values: dict[str, str]) -> None:
        """Embed key-value metadata (e.g. name "run": seed, command line, version)."""
        self._check_open()
        self._writer.add_metadata(name, {str(k): str(v) for k, v in values.items()})
        self._flush(self._last_flush_ns)

    # -- the per-message path --------------------------------------------------------------

    def _text(self, topic: _Topic, values: tuple) -> str:
        """The whole JSON object of a record's values (its numbers, then the rest)."""
        count = topic.count
        numbers = values[:count]
        tail_texts = topic.tail_texts
        rest = tail_texts(values[count:], self._strings, self._string, _object_text) if tail_texts else ()
        try:
            # One C-level sum screens the whole tuple: None or a string raises TypeError, and
            # a NaN or infinity anywhere makes the sum non-finite (an overflowing sum of
            # finite values also lands here, harmlessly: the slow path is only slower).
            total = sum(numbers)
            if total - total == 0.0:
                return topic.fast % (numbers + rest)
        except (TypeError, OverflowError):
            pass
        return topic.slow % self._number_texts(topic, numbers) + topic.tail % rest

    @staticmethod
    def _number_texts(topic: _Topic, values: tuple) -> tuple[str, ...]:
        out = []
        for name, spec, x in zip(topic.number_names, topic.specs, values):
            if x is None:
                out.append("null")
                continue
            if isinstance(x, (str, bytes, bytearray)):
                raise TypeError(f"{topic.topic} {name}: expected a number or None, got {x!r}")
            try:
                v = float(x)
            except OverflowError:
                out.append("null")
                continue
            out.append(spec % v if v - v == 0.0 else "null")
        return tuple(out)

    def _string(self, s: object) -> str:
        """A string's JSON text, cached (states, kinds and reasons repeat)."""
        try:
            text = self._strings.get(s)
        except TypeError:  # not hashable: not a string, written as its str()
            return json.dumps(_as_text(s))
        if text is None:
            text = json.dumps(_as_text(s))
            if len(self._strings) < _STRING_CACHE_SIZE:
                self._strings[s] = text
        return text

    def _put(self, channel_id: int, t_s: float, data: bytes) -> int:
        if self.simulated:
            ns = round(t_s * 1e9)
            if ns < 0:
                raise ValueError(f"t_s must be >= 0 in a simulated log, got {t_s!r}")
        else:
            ns = self._utc_minus_monotonic_ns + _monotonic_ns()
        # Flushing before the add keeps messages of one instant (a tick's state and truth)
        # in one chunk; what is in memory still spans less than a flush period.
        if ns - self._last_flush_ns >= self._flush_period_ns:
            self._flush(ns)
        self._add(channel_id, ns, data)
        return ns

    def _now_ns(self) -> int:
        """Log time now: 0 in simulation (no wall clock in the file), else UTC ns."""
        return 0 if self.simulated else self._utc_minus_monotonic_ns + _monotonic_ns()

    def _flush(self, ns: int) -> None:
        self._writer.flush()
        self._last_flush_ns = ns

    def _register(self, topic: _Topic) -> None:
        self._check_open()
        schema_id = self._writer.register_schema(topic.schema_name, "jsonschema", topic.schema)
        topic.channel_id = self._writer.register_channel(topic.topic, "json", schema_id)

    def _check_open(self) -> None:
        if self._closed:
            raise ValueError(f"{self.path}: the log is closed")


#: the calls an abandoned log takes without writing
WRITING_CALLS = ("tick", "write_ticks", "timing", "write_timing", "link", "write_link", "event",
                 "write_event", "attach", "metadata", "close")


def _ignore(*_: Any, **__: Any) -> None:
    return None


def disable(log: Any) -> None:
    """From now on every writing call of `log` is taken and nothing written."""
    for name in WRITING_CALLS:
        setattr(log, name, _ignore)


def _closed_add(*_: Any) -> None:
    raise ValueError("the log is closed")


# The JSON text of each kind of value that is not a number, as an expression of the value
# `{v}`, `strings` (the cache of strings' texts), `string` (RunLog._string) and `obj`.
_TAIL_TEXT = {
    "string": "((strings.get({v}) or string({v})) if {v}.__class__ is str else string({v}))",
    "segment": '("null" if {v} is None else "%d" % {v})',
    "bool": '("true" if {v} else "false")',
    "object": '("null" if {v} is None else obj({v}))',
}


def _tail_texts(kinds: list[str]) -> Callable[..., tuple[str, ...]]:
    """A function that gives the JSON texts of a record's values that are not numbers (in
    its table's order), compiled once per topic from their kinds: one call per record."""
    names = [f"v{i}" for i in range(len(kinds))]
    texts = "".join(_TAIL_TEXT[kind].format(v=name) + ", " for kind, name in zip(kinds, names))
    unpack = f"    {''.join(n + ', ' for n in names)}= values\n" if names else ""
    source = f"def tail_texts(values, strings, string, obj):\n{unpack}    return ({texts})\n"
    env: dict[str, Any] = {}
    exec(source, env)  # noqa: S102 - our own text, built from the kinds above
    return env["tail_texts"]


def _object_text(value: Any) -> str:
    """A JSON object's text, its non-finite numbers null."""
    return json.dumps(_finite(value), allow_nan=False)


def _finite(value: Any) -> Any:
    """`value` (a JSON object's contents) with every non-finite float as None."""
    if isinstance(value, float):
        return value if value - value == 0.0 else None
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def _as_text(s: object) -> str:
    """A caller's string; None is "" and anything else its str(), so logging never fails."""
    if isinstance(s, str):
        return s
    return "" if s is None else str(s)

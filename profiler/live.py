"""The live view: a run's log topics served as they are written, over the Foxglove WebSocket
protocol (the `live` extra, foxglove-sdk), so the Foxglove app shows the dive as it happens
with the same layout as a log (foxglove/profiler-layout.json).

`LiveView` is the server (a context manager); `LiveLog` wraps a run log so that every
message it writes is also published on the topic it is logged on, with the log's JSON
schemas. Messages nobody subscribes to cost a dictionary and a check.
"""
from __future__ import annotations

import dataclasses
import inspect
import math
import time
from typing import Any, Callable

from common.errors import InputError
from profiler.log import topics
from profiler.log.writer import RunLog

DEFAULT_PORT = 8765  # the Foxglove app's default for a WebSocket connection

# Each call's argument names, in the order RunLog takes them, and the topic's schema.
_CALLS = {call: (spec.topic, spec.title, spec.fields) for call, spec in (
    ("state", topics.STATE), ("truth", topics.TRUTH), ("event", topics.EVENT),
    ("timing", topics.TIMING), ("link", topics.LINK))}
_NAMES = {call: tuple(inspect.signature(getattr(RunLog, call)).parameters)[1:]
          for call in ("state", "truth", "event", "timing")}
TOPICS = tuple(topic for topic, _, _ in _CALLS.values())


def _json_value(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None  # as in the log: null, never NaN
    return v


class LiveView:
    """A Foxglove WebSocket server on host:port (port 0: a free one, see `port`), loopback by
    default. InputError when foxglove-sdk is missing or the port cannot be had."""

    def __init__(self, port: int = DEFAULT_PORT, host: str = "127.0.0.1", name: str = "profiler"):
        if not 0 <= port <= 65535:
            raise InputError(f"--foxglove {port}: a TCP port is 0 to 65535")
        self._want = (host, port, name)
        self._server: Any = None
        self._context: Any = None
        self._channels: dict[str, Any] = {}
        self._foxglove: Any = None

    def __enter__(self) -> "LiveView":
        try:
            import foxglove
        except ImportError:
            raise InputError("--foxglove needs foxglove-sdk, which is not installed: "
                             "pip install 'profiler[live]'") from None
        host, port, name = self._want
        self._foxglove = foxglove
        self._context = foxglove.Context()
        for topic, title, fields in _CALLS.values():
            # every topic advertised from the start: a layout finds its panels' topics at once
            self._channels[topic] = foxglove.Channel(
                topic, schema=foxglove.Schema(name=title, encoding="jsonschema",
                                              data=topics.schema(title, title, fields)),
                message_encoding="json", context=self._context)
        try:
            self._server = foxglove.start_server(name=name, host=host, port=port, context=self._context)
        except Exception as e:  # the SDK raises its own error types for a port in use
            raise InputError(f"--foxglove {port}: cannot serve the live view on {host}:{port}: {e}") from None
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._server is not None:
            self._server.stop()
            self._server = None
        for channel in self._channels.values():
            channel.close()
        self._channels = {}

    @property
    def port(self) -> int:
        return self._server.port

    @property
    def url(self) -> str:
        return f"ws://{self._want[0]}:{self.port}"

    def publish(self, topic: str, message: dict[str, Any], log_time_ns: int) -> None:
        channel = self._channels.get(topic)
        if channel is not None and channel.has_sinks():
            channel.log({k: _json_value(v) for k, v in message.items()}, log_time=log_time_ns)


class LiveLog:
    """`log`, whose messages are also published on `view`. log_time: t_s in simulation (as in
    the file), else the wall clock (UTC ns), which is what a live view plots against."""

    def __init__(self, log: Any, view: LiveView, *, simulated: bool = False,
                 clock_ns: Callable[[], int] = time.time_ns):
        self._log = log
        self._view = view
        self._simulated = simulated
        self._clock_ns = clock_ns

    def _ns(self, t_s: float) -> int:
        return round(t_s * 1e9) if self._simulated else self._clock_ns()

    def _publish(self, call: str, args: tuple) -> None:
        topic = _CALLS[call][0]
        self._view.publish(topic, dict(zip(_NAMES[call], args)), self._ns(args[0]))

    def state(self, *args: Any) -> None:
        self._log.state(*args)
        self._publish("state", args)

    def truth(self, *args: Any) -> None:
        self._log.truth(*args)
        self._publish("truth", args)

    def ticks(self, *ticks: tuple[tuple | None, tuple | None]) -> None:
        self._log.ticks(*ticks)
        for state, truth in ticks:
            if state is not None:
                self._publish("state", state)
            if truth is not None:
                self._publish("truth", truth)

    def event(self, *args: Any) -> None:
        self._log.event(*args)
        self._publish("event", args)

    def timing(self, *args: Any) -> None:
        self._log.timing(*args)
        self._publish("timing", args)

    def link(self, t_s: float, status: Any) -> None:
        self._log.link(t_s, status)
        fields = dataclasses.asdict(status) if dataclasses.is_dataclass(status) else dict(status._asdict())
        self._view.publish(topics.FLOAT_LINK, {"t_s": t_s, **fields}, self._ns(t_s))

    def __getattr__(self, name: str) -> Any:
        return getattr(self._log, name)  # attach, metadata, ...: the log's own

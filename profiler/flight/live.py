"""The live view: a run's log topics served as they are written, over the Foxglove WebSocket
protocol (the `live` extra, foxglove-sdk), so the Foxglove app shows the dive as it happens
with the same layout as a log (foxglove/profiler-layout.json).

`LiveView` is the server (a context manager); `LiveLog` is a sink that hands every record
to a run log and also publishes it on the topic it is logged on, with the log's JSON
schemas. Messages nobody subscribes to cost a dictionary and a check.
"""
from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any, Callable

from common.errors import InputError
from profiler.log import topics

if TYPE_CHECKING:
    from hal.types import LinkStatus, Truth
    from profiler.brain.records import LoopTiming, MissionEvent, Tick
    from profiler.log.sink import Sink

DEFAULT_PORT = 8765  # the Foxglove app's default for a WebSocket connection

TOPICS = tuple(spec.topic for spec in topics.TOPICS)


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
        for spec in topics.TOPICS:
            # every topic advertised from the start: a layout finds its panels' topics at once
            self._channels[spec.topic] = foxglove.Channel(
                spec.topic, schema=foxglove.Schema(name=spec.title, encoding="jsonschema",
                                                   data=topics.schema(spec.title, spec.title, spec.fields)),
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


def _message(spec: topics.TopicSpec, record: Any, t_s: float | None = None) -> dict[str, Any]:
    """A record as its topic's message: its table's fields by name (`t_s` given for the
    records the log writes at their tick's time)."""
    return {f.name: t_s if t_s is not None and f.name == "t_s" else getattr(record, f.source or f.name)
            for f in spec.fields}


class LiveLog:
    """A sink (profiler.log.sink.Sink) that hands every record to `log` and publishes it on
    `view`. log_time: t_s in simulation (as in the file), else the wall clock (UTC ns),
    which is what a live view plots against."""

    def __init__(self, log: Sink, view: LiveView, *, simulated: bool = False,
                 clock_ns: Callable[[], int] = time.time_ns):
        self._log = log
        self._view = view
        self._simulated = simulated
        self._clock_ns = clock_ns

    def _ns(self, t_s: float) -> int:
        return round(t_s * 1e9) if self._simulated else self._clock_ns()

    def tick(self, tick: Tick, truth: Truth | None = None) -> None:
        self._log.tick(tick, truth)
        ns = self._ns(tick.t_s)
        self._view.publish(topics.FLOAT_STATE, _message(topics.STATE, tick), ns)
        if truth is not None:
            self._view.publish(topics.SIM_TRUTH, _message(topics.TRUTH, truth, tick.t_s), ns)

    def event(self, event: MissionEvent) -> None:
        self._log.event(event)
        self._view.publish(topics.MISSION_EVENT, _message(topics.EVENT, event), self._ns(event.t_s))

    def timing(self, timing: LoopTiming) -> None:
        self._log.timing(timing)
        self._view.publish(topics.FLOAT_TIMING, _message(topics.TIMING, timing), self._ns(timing.t_s))

    def link(self, t_s: float, status: LinkStatus) -> None:
        self._log.link(t_s, status)
        self._view.publish(topics.FLOAT_LINK, _message(topics.LINK, status, t_s), self._ns(t_s))

    def close(self) -> None:
        self._log.close()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._log, name)  # attach, metadata, abandon, ...: the log's own

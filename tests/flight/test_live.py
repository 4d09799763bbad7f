"""The live view (profiler run --foxglove): the log's topics over the Foxglove WebSocket
protocol, checked with a WebSocket client as the Foxglove app would connect. Loopback only,
free ports, bounded waits."""
from __future__ import annotations

import asyncio
import json
import re
import struct
import subprocess
import sys

import pytest

pytest.importorskip("foxglove", reason="the live extra: pip install 'profiler[live]'")
websockets = pytest.importorskip("websockets")

from tests.helpers import tick_record  # noqa: E402
from hal.types import Truth  # noqa: E402
from profiler.flight import live  # noqa: E402
from profiler.brain.records import MissionEvent  # noqa: E402
from tests.helpers import ROOT  # noqa: E402

SUBPROTOCOL = "foxglove.sdk.v1"
WAIT_S = 20.0


class _Log:
    """Stands for a RunLog: remembers what it was given."""

    def __init__(self):
        self.calls = []

    def __getattr__(self, name):
        return lambda *args: self.calls.append((name, args))


async def _subscribe(url: str, topic: str, count: int, then=None) -> tuple[dict, list[dict]]:
    """Connect, wait for the advertisement, subscribe to `topic`, call `then()`, and collect
    `count` of its messages (JSON)."""
    async with websockets.connect(url, subprotocols=[SUBPROTOCOL], open_timeout=WAIT_S) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        channels: dict = {}
        while topic not in channels:
            msg = json.loads(await asyncio.wait_for(ws.recv(), WAIT_S))
            if msg["op"] == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 3, "channelId": channels[topic]["id"]}]}))
        if then is not None:
            await asyncio.sleep(0.2)  # the subscription reaches the server first
            then()
        got = []
        while len(got) < count:
            msg = await asyncio.wait_for(ws.recv(), WAIT_S)
            if isinstance(msg, bytes):
                op, sub, _ = struct.unpack_from("<BIQ", msg)
                assert (op, sub) == (1, 3)
                got.append(json.loads(msg[13:]))
        return channels, got


def test_the_server_advertises_every_topic_and_sends_a_subscriber_its_messages():
    log = _Log()
    with live.LiveView(port=0) as view:
        tee = live.LiveLog(log, view, simulated=True)

        def publish():
            tee.tick(tick_record(t_s=1.5, depth_m=2.0, depth_est_m=2.01, piston_mm=1.0, piston_est_mm=1.1,
                                 piston_ref_mm=1.2, voltage_v=0.5, target_depth_m=2.0, reference_depth_m=None,
                                 integrator_mm=1.3, segment=1, p_mm=0.1),
                     Truth(1.5, 2.0, 0.0, 1.0, float("nan")))
            tee.event(MissionEvent(1.5, "fault", "hold", "hold", "a reason", 1))

        channels, got = asyncio.run(_subscribe(view.url, "/float/state", 1, publish))
    assert set(live.TOPICS) <= set(channels)
    assert channels["/float/state"]["schemaEncoding"] == "jsonschema"
    properties = json.loads(channels["/float/state"]["schema"])["properties"]
    assert properties["voltage_v"]["type"] == "number"
    assert properties["depth_est_m"]["type"] == ["number", "null"]  # null before the first reading
    state = got[0]
    assert state["t_s"] == 1.5 and state["depth_est_m"] == 2.01 and state["reference_depth_m"] is None
    assert state["state"] == "hold" and state["segment"] == 1 and state["saturated"] is False
    # the log got everything too
    assert [c[0] for c in log.calls] == ["tick", "event"]


def test_the_layout_covers_every_topic():
    text = (ROOT / "foxglove" / "profiler-layout.json").read_text()
    for topic in live.TOPICS:
        assert f'"{topic}' in text, topic


def test_a_port_in_use_is_bad_input():
    from common.errors import InputError

    with live.LiveView(port=0) as view:
        with pytest.raises(InputError, match=f"--foxglove {view.port}: cannot serve"):
            with live.LiveView(port=view.port):
                pass


def test_run_serves_the_dive_live(tmp_path):
    mission = tmp_path / "m.yaml"
    mission.write_text("name: live\nlimits: {max_depth_m: 4.5}\nsegments:\n"
                       "  - dive: {depth_m: 1.0, timeout_s: 300}\n  - surface: {}\n")
    run = subprocess.Popen([sys.executable, "-m", "profiler.cli", "run", str(mission), "--hal", "sim",
                            "--foxglove", "0", "--log", str(tmp_path / "r.mcap"), "--quiet"],
                           cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        line = run.stderr.readline()  # the first line says where the live view is
        m = re.search(r"live view: (ws://127\.0\.0\.1:\d+)", line)
        assert m, line + (run.stderr.read() if run.poll() is not None else "")
        channels, got = asyncio.run(_subscribe(m.group(1), "/float/state", 10))
        assert "/mission/event" in channels and "/float/timing" in channels
        assert [s["t_s"] for s in got] == sorted(s["t_s"] for s in got)
        assert all(s["state"] in ("dive", "idle") for s in got)
    finally:
        run.kill()
        run.wait(timeout=WAIT_S)
        run.stderr.close()

"""A model of the I/O board's firmware (firmware/profiler_io/profiler_io.ino) in Python, for
the virtual Arduino (sim.virtual_arduino): the same frames, watchdog, travel limits, status
flags and counters, on the device's clock (s). Pure: bytes and times in, bytes out.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable

from hal.wire import (DUTY_FULL_SCALE, RELEASE_KEY, Config, Decoder, Info, Motor, Release, Status,
                      Telemetry, encode)

FIRMWARE_VERSION = 0x0100          # board.h
INFO_EVERY_FRAMES = 50
PISTON_VALID_COUNTS = (20, 1003)   # outside: open or shorted transmitter
WATCHDOG_MS_RANGE = (100, 10000)


@dataclass(frozen=True)
class BoardConfig:
    """What the firmware enforces; board.h's defaults until the host configures it."""

    limit_low_counts: int = 102
    limit_high_counts: int = 922
    watchdog_ms: int = 500
    failsafe_duty_bp: int = DUTY_FULL_SCALE
    full_travel_ms: int = 12000


class FirmwareModel:
    """The firmware's behaviour, one call per event: `receive` bytes from the host, `tick`
    with a fresh position reading, `telemetry` to send a sample."""

    def __init__(self, reset_cause: int = 1):
        self.config = BoardConfig()
        self.reset_cause = reset_cause
        self.decoder = Decoder()
        self.tx_seq = 0
        self.configured = False
        self.config_rejected = False
        self.info_due = True
        self.rx_ok = 0
        self.rx_wrong_type = 0
        self.ack_seq = 0
        self.latency_us = 0xFFFF
        self._sent: dict[int, float] = {}     # telemetry seq -> device time sent, s
        self.cmd_duty_bp = 0
        self.duty_bp = 0                      # applied
        self.last_motor_s = 0.0               # the watchdog runs from boot
        self.failsafe = False
        self.failsafe_since_s = 0.0
        self.watchdog_trips = 0
        self.piston_counts = 512
        self.frames_sent = 0
        self.last_motor: Motor | None = None
        self.motors_received = 0
        self.last_telemetry_seq = 0
        self.released = False                 # the drop weight's burn wire was driven

    def piston_fault(self) -> bool:
        lo, hi = PISTON_VALID_COUNTS
        return not lo <= self.piston_counts <= hi

    def receive(self, data: bytes, t_s: float) -> None:
        for frame in self.decoder.feed(data):
            self._handle(frame, t_s)

    def tick(self, t_s: float, piston_counts: int) -> None:
        self.piston_counts = piston_counts
        self._watchdog(t_s)
        self._apply(t_s)

    def telemetry(self, t_s: float, pressure_pa: int | None, temperature_centi_c: int) -> bytes:
        """The TELEMETRY frame of the sample at t_s (and an INFO when one is due)."""
        status = 0
        if pressure_pa is None:
            status |= Status.PRESSURE_FAULT
            pressure_pa, temperature_centi_c = 0, 0
        if self.configured:
            status |= Status.CONFIGURED
        if self.failsafe:
            status |= Status.FAILSAFE
        if self.config_rejected:
            status |= Status.CONFIG_REJECTED
        if self.released:
            status |= Status.RELEASED
        c = self.config
        if self.piston_fault():
            status |= Status.PISTON_FAULT
        else:
            if self.piston_counts <= c.limit_low_counts:
                status |= Status.LIMIT_LOW
            if self.piston_counts >= c.limit_high_counts:
                status |= Status.LIMIT_HIGH
        seq = self._seq()
        self.last_telemetry_seq = seq
        self._sent[seq] = t_s
        self._sent.pop((seq - 8) & 0xFF, None)
        out = encode(Telemetry(seq, round(t_s * 1000) & 0xFFFFFFFF, pressure_pa, temperature_centi_c,
                               self.piston_counts, self.duty_bp, int(status),
                               (self.decoder.bad + self.rx_wrong_type) & 0xFFFF, self.rx_ok & 0xFFFF,
                               self.ack_seq, self.latency_us, self.watchdog_trips & 0xFF))
        self.frames_sent += 1
        if self.info_due or self.frames_sent % INFO_EVERY_FRAMES == 0:
            self.info_due = False
            out += encode(Info(self._seq(), FIRMWARE_VERSION, c.limit_low_counts, c.limit_high_counts,
                               c.watchdog_ms, c.failsafe_duty_bp, c.full_travel_ms, self.reset_cause))
        return out

    # -- internals -------------------------------------------------------------------------

    def _seq(self) -> int:
        s = self.tx_seq
        self.tx_seq = (s + 1) & 0xFF
        return s

    def _handle(self, frame, t_s: float) -> None:
        if isinstance(frame, Motor):
            self.cmd_duty_bp = max(-DUTY_FULL_SCALE, min(DUTY_FULL_SCALE, frame.duty_bp))
            self.last_motor_s = t_s
            self.last_motor = frame
            self.motors_received += 1
            self.failsafe = False
            sent = self._sent.get(frame.ref_seq)
            self.latency_us = 0xFFFF if sent is None else min(65534, max(0, round((t_s - sent) * 1e6)))
            self._apply(t_s)
        elif isinstance(frame, Config):
            wd_lo, wd_hi = WATCHDOG_MS_RANGE
            if (frame.limit_low_counts < frame.limit_high_counts <= 1023
                    and wd_lo <= frame.watchdog_ms <= wd_hi
                    and abs(frame.failsafe_duty_bp) <= DUTY_FULL_SCALE):
                self.config = BoardConfig(frame.limit_low_counts, frame.limit_high_counts,
                                          frame.watchdog_ms, frame.failsafe_duty_bp, frame.full_travel_ms)
                self.configured = True
                self.config_rejected = False
            else:
                self.config_rejected = True
            self.info_due = True
            self._apply(t_s)
        elif isinstance(frame, Release):
            if frame.key == RELEASE_KEY:
                self.released = True
        else:
            self.rx_wrong_type += 1
            return
        self.rx_ok += 1
        self.ack_seq = frame.seq

    def _watchdog(self, t_s: float) -> None:
        if not self.failsafe and (t_s - self.last_motor_s) * 1000 > self.config.watchdog_ms:
            self.failsafe = True
            self.failsafe_since_s = t_s
            self.watchdog_trips += 1

    def _apply(self, t_s: float) -> None:
        c = self.config
        duty = c.failsafe_duty_bp if self.failsafe else self.cmd_duty_bp
        if self.piston_fault():
            if self.failsafe and (t_s - self.failsafe_since_s) * 1000 > c.full_travel_ms:
                duty = 0
        else:
            if duty > 0 and self.piston_counts >= c.limit_high_counts:
                duty = 0
            if duty < 0 and self.piston_counts <= c.limit_low_counts:
                duty = 0
        self.duty_bp = duty



class Rig:
    """What the two stand-in boards on a pseudo-terminal share (the Python model,
    sim.virtual_arduino, and the emulated firmware, sim.hil): a context manager over their
    own start/close, and waiting on their thread. Subclasses set `_cond` (a Condition the
    thread notifies after each step) and `error` (what stopped the thread, or None)."""

    _cond: Any
    error: BaseException | None

    def start(self) -> None:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def wait_until(self, predicate: Callable[[Any], bool], timeout_s: float) -> bool:
        """Block until predicate(self) holds after a step, or timeout_s of wall time; raise
        what stopped the rig's thread, if anything did."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not predicate(self):
                if self.error is not None:
                    raise self.error
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(min(left, 0.05))
        return True


def rig_main(argv: list[str] | None, prog: str, description: str, open_rig: Callable[..., Rig],
             status: Callable[[Any], str], speed_help: str = "x real time (default 1)",
             options: Callable[[Any], None] | None = None) -> int:
    """The command line of a stand-in board (`python -m sim.virtual_arduino`, `python -m
    sim.hil`): --plant, --link, --speed, --seed (and `options`' own), then the board on a
    pty until SIGINT or SIGTERM, with `status(rig)` printed every second. `open_rig(plant,
    args, default_link)` makes the rig; a bad plant file is exit 2 with its place."""
    import argparse
    import signal
    import sys
    import tempfile
    import threading
    from pathlib import Path

    from common.errors import InputError
    from sim.plant_file import load_plant

    ap = argparse.ArgumentParser(prog=prog, description=description)
    ap.add_argument("--plant", metavar="PLANT.yaml", help="the simulated float (default: the paper's)")
    ap.add_argument("--link", metavar="PATH", help="a stable symlink to the pty (default: a temporary one)")
    ap.add_argument("--speed", type=float, default=1.0, help=speed_help)
    if options is not None:
        options(ap)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    try:
        plant, _ = load_plant(args.plant)
    except InputError as e:
        print(e, file=sys.stderr)
        return 2
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    with tempfile.TemporaryDirectory() as tmp, open_rig(plant, args, Path(tmp)) as rig:
        print(f"the board is on {rig.port}; Ctrl-C to stop", flush=True)
        while not stop.wait(1.0):
            if rig.error is not None:
                raise rig.error
            s = rig.state
            print(f"t {rig.t_s:8.1f} s  depth {s.depth_m:6.3f} m  piston {s.piston_mm:+6.2f} mm  "
                  f"{status(rig)}", flush=True)
    return 0

"""A virtual Arduino on a pseudo-terminal: the I/O board's firmware (sim.board) in front of
the simulated plant, speaking the wire protocol, so that SerialHal and `profiler run --hal
serial` can be tested fast without the emulator (the emulator's tests are sim.hil's).

One step per telemetry period of device time: sense (the plant's sensors, with their noise
and faults), send TELEMETRY, take in what the host sent, advance the plant with the duty the
firmware applies (zero-order hold over the step). Pacing: `speed` times real time; with
`lockstep` a step also ends as soon as the host's answer to its telemetry has arrived, so a
host that keeps up runs as fast as it can and one that stops (killed, unplugged) sees the
device run on at `speed`. Link faults are injected on the byte streams (`corrupt`, `drop`),
by `silence`, `unplug`/`replug` and `restart` (a firmware reboot).

Use as a context manager; it runs in a thread of its own.
"""
from __future__ import annotations

import errno
import os
import random
import select
import threading
import time
import tty
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
from pydantic import Field

from common.params import Params
from hal.wire import DUTY_FULL_SCALE
from sim.board import FirmwareModel, Rig, rig_main
from sim.plant import PlantConfig, PlantState, make_plant
from sim.plant_file import load_plant as load_plant  # the plant loader, where it was
from sim.sensors import Sensors

STANDARD_GRAVITY_M_S2 = 9.80665


_PLANTS: dict[tuple[PlantConfig, float], object] = {}


def _warm_plant(config: PlantConfig, step_s: float | None = None):
    """The plant of a configuration, shared (a plant is stateless apart from its caches) and
    warmed up for steps of step_s (default: the sensor period): the first crossing of each
    contact (leaving the surface, the end stops) with a new step builds caches that take up
    to half a second, which would stall a real-time board."""
    step_s = 1.0 / config.sensors.rate_hz if step_s is None else step_s
    key = (config, step_s)
    plant = _PLANTS.get(key)
    if plant is None:
        plant = next((p for (c, _), p in _PLANTS.items() if c == config), None) or make_plant(config)
        s = plant.initial_state()
        max_v = config.actuator.max_voltage_v
        for voltage_v, duration_s in ((0.0, 0.1), (-max_v, 8.0), (max_v, 12.0), (0.0, 0.1)):
            for _ in range(round(duration_s / step_s)):
                s = plant.step(s, voltage_v, step_s)
        _PLANTS[key] = plant
    return plant


class BoardParams(Params):
    """The hardware around the virtual board: what a SerialHal configuration must match."""

    surface_pressure_pa: float = Field(101325.0, gt=0, description="air pressure at the surface, Pa")
    water_density_kg_m3: float = Field(997.0, gt=900, lt=1100, description="the pool's water, kg/m³")
    temperature_c: float = Field(20.0, description="water temperature, °C")
    pressure_resolution_pa: float = Field(10.0, gt=0, description="MS5837-30BA output step, Pa (0.1 mbar)")
    piston_zero_counts: float = Field(512.0, description="ADC counts at piston 0 mm")
    piston_counts_per_mm: float = Field(16.4, description="ADC counts per mm")
    supply_voltage_v: float = Field(14.0, gt=0, description="motor supply, V")


@dataclass(frozen=True, slots=True)
class DeviceStep:
    """The plant and the firmware at the start of one step (for tests and tools)."""

    t_s: float
    depth_m: float
    velocity_m_s: float
    piston_mm: float
    duty_bp: int
    failsafe: bool
    rx_bad: int
    host_connected: bool


class VirtualArduino(Rig):
    """The virtual board; `port` is the pseudo-terminal (or the stable symlink `link`)."""

    def __init__(self, plant: PlantConfig = PlantConfig(), board: BoardParams = BoardParams(), *,
                 seed: int = 0, speed: float = 1.0, lockstep: bool = True,
                 link: str | os.PathLike[str] | None = None, history: int = 100_000):
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed!r}")
        self.plant_config = plant
        self.board = board
        self.speed = speed
        self.lockstep = lockstep
        self._plant = _warm_plant(plant)
        self._sensors = Sensors(plant.sensors, plant.faults, np.random.default_rng(seed))
        self._rng = random.Random(seed)
        self._period_s = 1.0 / plant.sensors.rate_hz
        self._state: PlantState = self._plant.initial_state()
        self._fw = FirmwareModel(reset_cause=1)
        self._weight_dropped = False
        self._link = Path(link) if link is not None else None
        self._master: int | None = None
        self._slave: int | None = None
        self._slave_name = ""
        self._actions: deque[Callable[[], None]] = deque()
        self._faults = {"tx": {"corrupt": 0, "drop": 0}, "rx": {"corrupt": 0, "drop": 0}}
        self._silent_until_s = -1.0
        self._boot_s = 0.0          # device time of the last (re)boot: the firmware's clock is t - boot
        self._t_s = 0.0
        self.history: deque[DeviceStep] = deque(maxlen=history)
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None
        self.bytes_dropped_full = 0  # bytes lost because nobody read the pty (no back-pressure)
        self._open_pty()

    # -- control (from any thread) -------------------------------------------------------------

    @property
    def port(self) -> str:
        """The path a host opens: the symlink when one was asked for, else the pty."""
        return str(self._link) if self._link is not None else self._slave_name

    @property
    def firmware(self) -> FirmwareModel:
        return self._fw

    @property
    def t_s(self) -> float:
        return self._t_s

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="virtual-arduino", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
        self._close_pty()
        if self._link is not None:
            try:
                self._link.unlink()
            except FileNotFoundError:
                pass

    def corrupt(self, direction: str, count: int) -> None:
        """Flip one bit in each of the next `count` bytes: tx = board to host, rx = host to board."""
        self._actions.append(lambda: self._add_fault(direction, "corrupt", count))

    def drop(self, direction: str, count: int) -> None:
        """Lose the next `count` bytes in that direction."""
        self._actions.append(lambda: self._add_fault(direction, "drop", count))

    def silence(self, duration_s: float) -> None:
        """Send nothing for duration_s of device time (the board keeps running)."""
        self._actions.append(lambda: setattr(self, "_silent_until_s", self._t_s + duration_s))

    def unplug(self) -> None:
        """The USB cable is pulled: the pty goes away (the board runs on by itself)."""
        self._actions.append(self._close_pty)

    def replug(self) -> None:
        """A new pty; the symlink, if any, points to it."""
        self._actions.append(self._open_pty)

    def restart(self) -> None:
        """The firmware reboots: default configuration, its clock from 0, watchdog from boot."""
        def reboot() -> None:
            self._fw = FirmwareModel(reset_cause=8)
            self._fw.last_motor_s = 0.0
            self._boot_s = self._t_s
        self._actions.append(reboot)


    @property
    def state(self) -> PlantState:
        return self._state

    # -- the device thread -----------------------------------------------------------------

    def _add_fault(self, direction: str, kind: str, count: int) -> None:
        self._faults[direction][kind] += count

    def _open_pty(self) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)            # no echo, no line discipline before a host configures it
        os.set_blocking(master, False)
        self._master, self._slave = master, slave
        self._slave_name = os.ttyname(slave)
        if self._link is not None:
            tmp = self._link.with_name(self._link.name + ".new")
            try:
                tmp.unlink()
            except FileNotFoundError:
                pass
            tmp.symlink_to(self._slave_name)
            os.replace(tmp, self._link)

    def _close_pty(self) -> None:
        for fd in (self._master, self._slave):
            if fd is not None:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._master = self._slave = None

    def _run(self) -> None:
        try:
            self._loop()
        except BaseException as e:  # noqa: BLE001 - reported to the waiting test
            self.error = e
            with self._cond:
                self._cond.notify_all()

    def _loop(self) -> None:
        period = self._period_s
        wall_period = period / self.speed
        k = 0
        wall0 = time.monotonic()
        while not self._stop.is_set():
            while self._actions:
                self._actions.popleft()()
            t = k * period
            self._t_s = t
            fw = self._fw
            s = self._state
            sample = self._sensors.measure(t, s.depth_m, s.piston_mm)
            counts = 512
            if sample.piston_mm is not None:
                b = self.board
                counts = min(1023, max(0, round(b.piston_zero_counts + sample.piston_mm * b.piston_counts_per_mm)))
            fw.tick(t - self._boot_s, counts)
            pressure = None
            if sample.depth_m is not None:
                b = self.board
                p = b.surface_pressure_pa + b.water_density_kg_m3 * STANDARD_GRAVITY_M_S2 * sample.depth_m
                pressure = round(p / b.pressure_resolution_pa) * round(b.pressure_resolution_pa)
            sent = not sample.missing and t >= self._silent_until_s
            if sent:
                self._send(fw.telemetry(t - self._boot_s, pressure, round(self.board.temperature_c * 100)))
            with self._cond:
                self.history.append(DeviceStep(t, s.depth_m, s.velocity_m_s, s.piston_mm, fw.duty_bp,
                                               fw.failsafe, fw.decoder.bad, self._master is not None))
                self._cond.notify_all()
            # take in the host's bytes until the step ends
            telemetry_seq, motors_before = fw.last_telemetry_seq, fw.motors_received
            step_end = wall0 + (k + 1) * wall_period
            while True:
                now = time.monotonic()
                left = step_end - now
                if left <= 0 or self._stop.is_set():
                    break
                if self._master is None:
                    time.sleep(min(left, 0.01))
                    continue
                ready, _, _ = select.select([self._master], [], [], left)
                if ready:
                    self._receive(t + min(period, (time.monotonic() - (step_end - wall_period)) * self.speed))
                    m = self._fw.last_motor
                    if (self.lockstep and sent and m is not None and m.ref_seq == telemetry_seq
                            and self._fw.motors_received > motors_before):
                        wall0 -= step_end - time.monotonic()  # answered: start the next step now
                        break
            voltage = self._fw.duty_bp / DUTY_FULL_SCALE * self.board.supply_voltage_v
            k += 1
            self._state = self._plant.step(self._state, voltage, period, k * period)
            if self._fw.released and not self._weight_dropped:
                # The burn wire let the weight go: x_n moves in by its buoyancy (sim.simhal).
                self._weight_dropped = True
                self._state = self._state._replace(
                    leak_offset_mm=self._state.leak_offset_mm - self.plant_config.drop_weight_mm)

    def _receive(self, t_s: float) -> None:
        try:
            data = os.read(self._master, 4096)
        except OSError as e:
            if e.errno in (errno.EAGAIN, errno.EWOULDBLOCK):
                return
            if e.errno == errno.EIO:  # no host has the port open: nothing to read
                time.sleep(0.001)
                return
            raise
        data = self._mangle("rx", data)
        if data:
            self._fw.receive(data, t_s - self._boot_s)

    def _send(self, data: bytes) -> None:
        if self._master is None:
            return
        data = self._mangle("tx", data)
        try:
            n = os.write(self._master, data)
            self.bytes_dropped_full += len(data) - n
        except OSError as e:
            if e.errno not in (errno.EAGAIN, errno.EWOULDBLOCK, errno.EIO):
                raise
            self.bytes_dropped_full += len(data)

    def _mangle(self, direction: str, data: bytes) -> bytes:
        f = self._faults[direction]
        if not (f["corrupt"] or f["drop"]):
            return data
        out = bytearray()
        for b in data:
            if f["drop"]:
                f["drop"] -= 1
                continue
            if f["corrupt"]:
                f["corrupt"] -= 1
                b ^= 1 << self._rng.randrange(8)
            out.append(b)
        return bytes(out)


def wait_for_port(path: str, timeout_s: float = 5.0) -> None:
    """Block until the path exists (a symlink that a board creates)."""
    deadline = time.monotonic() + timeout_s
    while not os.path.exists(path):
        if time.monotonic() > deadline:
            raise TimeoutError(f"{path} did not appear within {timeout_s} s")
        time.sleep(0.01)


def main(argv: list[str] | None = None) -> int:
    """`python -m sim.virtual_arduino`: the virtual board on a pty until Ctrl-C."""
    return rig_main(argv, "python -m sim.virtual_arduino", "A virtual I/O board on a "
                    "pseudo-terminal, against the simulated plant, until Ctrl-C.",
                    lambda plant, args, tmp: VirtualArduino(plant, seed=args.seed, speed=args.speed,
                                                            lockstep=args.lockstep,
                                                            link=args.link or tmp / "ttyVIRTUAL"),
                    lambda dev: f"duty {dev.firmware.duty_bp / 100:+7.2f} %"
                                f"{'  FAILSAFE' if dev.firmware.failsafe else ''}",
                    options=lambda ap: ap.add_argument("--lockstep", action="store_true",
                                                       help="run as fast as the host answers"))


if __name__ == "__main__":
    raise SystemExit(main())

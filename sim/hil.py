"""Hardware in the loop without the hardware: the real firmware (firmware/build/profiler_io.elf)
runs in simavr inside the C harness firmware/build/profiler-hil, and this rig closes the loop
through the simulated plant.

How they exchange state: the rig drives the harness over a socket, in lock step, one text
line each way per `step_s` (5 ms) of AVR time: the rig sends the sensor inputs for the step
(the MS5837's pressure and temperature, the position transmitter's voltage on ADC0, from the
plant's state and the sensor noise), the harness runs the AVR for the step, paced to
`speed` times real time, and answers with the mean PWM duty it read from Timer1 and the
direction pin; the rig applies that voltage to the plant over the step (zero-order hold).
The AVR's UART is a pseudo-terminal, which the host opens like the Uno's USB serial port,
through a stable symlink (`link`) that survives `unplug`/`replug`.

Link faults are injected in the harness, on the bytes between the pty and the UART:
`corrupt`, `drop`; the cable by `unplug`/`replug`; a board reset by `reset`.

The rig runs in a thread of its own; use it as a context manager.
"""
from __future__ import annotations

import os
import socket
import subprocess
import threading
from collections import deque
from pathlib import Path

import numpy as np

from hal.wire import DUTY_FULL_SCALE
from sim.board import Rig, rig_main
from sim.plant import PlantConfig, PlantState
from sim.sensors import Sensors
from sim.virtual_arduino import STANDARD_GRAVITY_M_S2, BoardParams, DeviceStep, _warm_plant

ROOT = Path(__file__).resolve().parents[1]
FIRMWARE_DIR = ROOT / "firmware"
HARNESS = FIRMWARE_DIR / "build" / "profiler-hil"
FIRMWARE = FIRMWARE_DIR / "build" / "profiler_io.elf"
ADC_FULL_SCALE_MV = 5000.0   # AVCC
ADC_MAX_COUNTS = 1023        # simavr: counts = mV * 1023 / AVCC


class HilError(RuntimeError):
    """The harness could not be started or stopped answering."""


def build(timeout_s: float = 300.0) -> None:
    """`make -C firmware firmware hil`: the firmware and the harness (up to date: quick)."""
    r = subprocess.run(["make", "-s", "-C", str(FIRMWARE_DIR), "firmware", "hil"], capture_output=True,
                       text=True, timeout=timeout_s)
    if r.returncode != 0:
        raise HilError(f"make -C firmware firmware hil failed:\n{r.stdout}{r.stderr}")


class HilRig(Rig):
    def __init__(self, plant: PlantConfig = PlantConfig(), board: BoardParams = BoardParams(), *,
                 seed: int = 0, speed: float = 1.0, step_s: float = 0.005,
                 link: str | os.PathLike[str] | None = None, harness: Path = HARNESS,
                 firmware: Path = FIRMWARE, stderr_path: str | os.PathLike[str] | None = None,
                 history: int = 200_000):
        self.plant_config = plant
        self.board = board
        self.speed = speed
        self.step_s = step_s
        self._plant = _warm_plant(plant, step_s)
        self._sensors = Sensors(plant.sensors, plant.faults, np.random.default_rng(seed))
        self._state: PlantState = self._plant.initial_state()
        self._harness, self._firmware = Path(harness), Path(firmware)
        self._link = Path(link) if link is not None else None
        self._stderr_path = stderr_path
        self._proc: subprocess.Popen | None = None
        self._sock: socket.socket | None = None
        self._rfile = self._wfile = None
        self._pty = ""
        self._actions: deque[str] = deque()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._cond = threading.Condition()
        self.history: deque[DeviceStep] = deque(maxlen=history)
        self.error: BaseException | None = None
        self.t_s = 0.0
        self.duty_bp = 0
        self.bytes_tx = self.bytes_rx = self.bytes_dropped = 0
        self._last_depth_reading_m = 0.0

    # -- control ---------------------------------------------------------------------------

    @property
    def port(self) -> str:
        return str(self._link) if self._link is not None else self._pty

    @property
    def pty(self) -> str:
        """The pseudo-terminal itself (it changes at each replug; `port` does not)."""
        return self._pty

    @property
    def state(self) -> PlantState:
        return self._state

    def start(self) -> None:
        for path in (self._harness, self._firmware):
            if not path.exists():
                raise HilError(f"{path} not found: build it with `make -C firmware firmware hil`")
        ours, theirs = socket.socketpair()
        stderr = open(self._stderr_path, "w") if self._stderr_path else subprocess.DEVNULL
        try:
            self._proc = subprocess.Popen(
                [str(self._harness), str(self._firmware), "--speed", repr(self.speed),
                 "--step-us", str(round(self.step_s * 1e6)), "--control-fd", str(theirs.fileno())],
                pass_fds=(theirs.fileno(),), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                stderr=stderr)
        finally:
            theirs.close()
            if stderr is not subprocess.DEVNULL:
                stderr.close()
        self._sock = ours
        ours.settimeout(10.0)
        self._rfile = ours.makefile("r", encoding="ascii", newline="\n")
        self._wfile = ours.makefile("w", encoding="ascii", newline="\n")
        try:
            self._read_pty_line()
        except BaseException:
            self.close()
            raise
        self._thread = threading.Thread(target=self._run, name="hil-rig", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10)
        if self._proc is not None:
            try:
                if self._wfile is not None:
                    self._wfile.write("q\n")
                    self._wfile.flush()
            except OSError:
                pass
            try:
                self._proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        for f in (self._rfile, self._wfile, self._sock):
            if f is not None:
                try:
                    f.close()
                except OSError:
                    pass
        if self._link is not None:
            try:
                self._link.unlink()
            except FileNotFoundError:
                pass

    def corrupt(self, direction: str, count: int) -> None:
        """Flip one bit in each of the next `count` bytes (tx: board to host, rx: host to board)."""
        self._actions.append(f"c {_direction(direction)} {int(count)}")

    def drop(self, direction: str, count: int) -> None:
        self._actions.append(f"d {_direction(direction)} {int(count)}")

    def unplug(self) -> None:
        self._actions.append("u")

    def replug(self) -> None:
        self._actions.append("p")

    def reset(self) -> None:
        """The AVR resets (as when the Uno's port is opened with DTR, or a brown-out)."""
        self._actions.append("r")


    # -- the rig thread --------------------------------------------------------------------

    def _read_pty_line(self) -> None:
        line = self._rfile.readline()
        if not line.startswith("pty "):
            raise HilError(f"the harness said {line!r}, expected 'pty PATH'")
        self._pty = line.split(None, 1)[1].strip()
        if self._link is not None:
            tmp = self._link.with_name(self._link.name + ".new")
            try:
                tmp.unlink()
            except FileNotFoundError:
                pass
            tmp.symlink_to(self._pty)
            os.replace(tmp, self._link)

    def _run(self) -> None:
        try:
            self._loop()
        except BaseException as e:  # noqa: BLE001 - reported to the waiting test
            self.error = e
            with self._cond:
                self._cond.notify_all()

    def _loop(self) -> None:
        b = self.board
        step_s = self.step_s
        k = 0
        plugged = True
        while not self._stop.is_set():
            while self._actions:
                cmd = self._actions.popleft()
                self._wfile.write(cmd + "\n")
                self._wfile.flush()
                if cmd == "u":
                    plugged = False
                elif cmd == "p" and not plugged:
                    plugged = True
                    self._read_pty_line()
            s = self._state
            t = k * step_s
            sample = self._sensors.measure(t, s.depth_m, s.piston_mm)
            if sample.depth_m is not None:
                self._last_depth_reading_m = sample.depth_m
            pressure_pa = (b.surface_pressure_pa
                           + b.water_density_kg_m3 * STANDARD_GRAVITY_M_S2 * self._last_depth_reading_m)
            piston_mm = sample.piston_mm if sample.piston_mm is not None else s.piston_mm
            counts = b.piston_zero_counts + piston_mm * b.piston_counts_per_mm
            adc_mv = (counts + 0.5) * ADC_FULL_SCALE_MV / ADC_MAX_COUNTS
            self._wfile.write(f"s {pressure_pa:.1f} {b.temperature_c:.2f} {adc_mv:.2f}\n")
            self._wfile.flush()
            line = self._rfile.readline()
            if not line.startswith("t "):
                raise HilError(f"the harness said {line!r}, expected 't ...' (see its stderr)")
            _, avr_us, duty, tx, rx, dropped = line.split()
            duty_bp = int(duty)
            voltage_v = duty_bp / DUTY_FULL_SCALE * b.supply_voltage_v
            k += 1
            self._state = self._plant.step(s, voltage_v, step_s, k * step_s)
            with self._cond:
                self.t_s = int(avr_us) * 1e-6
                self.duty_bp = duty_bp
                self.bytes_tx, self.bytes_rx, self.bytes_dropped = int(tx), int(rx), int(dropped)
                self.history.append(DeviceStep(t, s.depth_m, s.velocity_m_s, s.piston_mm, duty_bp,
                                               False, 0, plugged))
                self._cond.notify_all()


def _direction(direction: str) -> str:
    if direction not in ("rx", "tx"):
        raise ValueError(f"direction must be 'rx' (host to board) or 'tx' (board to host), got {direction!r}")
    return direction


def main(argv: list[str] | None = None) -> int:
    """`python -m sim.hil`: the emulated board on a pty until Ctrl-C, for `profiler run --port`."""
    def open_rig(plant: PlantConfig, args, tmp: Path) -> HilRig:
        build()  # after the plant file is read: a bad one says so at once
        return HilRig(plant, seed=args.seed, speed=args.speed, link=args.link or tmp / "ttyUNO")

    return rig_main(argv, "python -m sim.hil", "The firmware in simavr on a pseudo-terminal, "
                    "against the simulated plant, until Ctrl-C.", open_rig,
                    lambda rig: f"duty {rig.duty_bp / 100:+7.2f} %  (pty {rig.pty})",
                    speed_help="x real time (default 1; 0: as fast as it goes)")


if __name__ == "__main__":
    raise SystemExit(main())

"""What crosses the hardware boundary: samples in, a voltage out, and the Hal protocol."""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

from common.records import by_name


@dataclass(frozen=True, slots=True)
class LinkStatus:
    """The health of a serial link to the I/O board, as of one Sample (hal.serial_hal).

    Counters are totals since the HAL was opened (the device's own u8/u16 counters are
    unwrapped), so a supervisor compares them over a window of its choice.
    """

    connected: bool            # the port is open (False while unplugged and reconnecting)
    frames_ok: int             # valid frames received (telemetry and info)
    frames_bad: int            # corrupted frames received (CRC, COBS, length, version, ...)
    frames_lost: int           # frames the device sent that never arrived intact (sequence gaps)
    frames_late: int           # telemetry that came after its sample had been declared missing
    samples_missing: int       # samples read() returned as missing (silence)
    remote_bad: int            # bad frames the device received (its count)
    remote_ok: int             # valid frames the device received (its count)
    commands_sent: int         # MOTOR frames written
    write_errors: int          # writes that failed or timed out
    device_resets: int         # firmware restarts seen (its clock started again)
    reconnects: int            # times the port was opened again after a loss
    failsafe: bool             # the firmware's watchdog has taken over the motor
    watchdog_trips: int        # times the firmware's watchdog took over (its count)
    device_status: int         # the raw status flags of the last telemetry (hal.wire.Status)
    loop_latency_s: float | None  # device-measured: telemetry sent -> the command answering it received, s
    temperature_c: float | None   # the pressure sensor's temperature, °C
    frames_rejected: int = 0   # valid frames dropped: duplicates, stale or replayed, the host's own types
    clock_jumps: int = 0       # telemetry whose clock leapt ahead of the host's (dropped: a fault)


class Sample(NamedTuple):
    """One reading of the sensors, at HAL time t_s (s).

    A reading that is missing or invalid is None; a whole sample that did not arrive in its
    period has `missing` set and both readings None, so the brain sees silence. `link` is
    the state of the serial link when there is one (None in simulation).
    """

    t_s: float
    depth_m: float | None
    piston_mm: float | None
    missing: bool = False
    link: LinkStatus | None = None


@by_name
class Truth(NamedTuple):
    """The simulated world at the same instant as the last Sample (simulation only): the
    record of /sim/truth, whose field table (profiler.log.topics.TRUTH_FIELDS) describes each
    field; the log writes it at the tick's t_s. Read by name only (common.records)."""

    t_s: float
    depth_m: float
    velocity_m_s: float
    piston_mm: float
    neutral_piston_mm: float


#: `make_record(Cls, (all fields in order))` builds a NamedTuple without its own constructor,
#: a Python function: made this way, one C call, the records made every tick (samples, plant
#: states, decisions, ticks, truths) cost less each (docs/speed.md).
make_record = tuple.__new__


@runtime_checkable
class Hal(Protocol):
    """The boundary to the hardware. The HAL is the clock: `read()` returns once per sample
    period of HAL time, with the sample marked missing when none arrived."""

    @property
    def sample_period_s(self) -> float: ...

    def read(self) -> Sample:
        """The next sample; blocks at most about one sample period."""
        ...

    def command(self, voltage_v: float) -> None:
        """Motor voltage, V (positive pushes the piston out: more volume, the float rises)."""
        ...

    def drop_weight(self) -> None:
        """Release the drop weight (the last resort: a burn wire or a release). Once; never
        raises."""
        ...

    def failsafe(self) -> None:
        """Drive to full buoyancy without the brain (the firmware's own watchdog action)."""
        ...

    def truth(self) -> Truth | None:
        """The simulator's truth for the last sample; None on real hardware."""
        ...

    def close(self) -> None: ...

    def __enter__(self) -> "Hal": ...

    def __exit__(self, *exc: object) -> None: ...


@runtime_checkable
class Timed(Protocol):
    """A HAL that knows when its last sample became available on the host's monotonic clock
    (time.monotonic, s): the runner measures its loop latency against it."""

    @property
    def received_s(self) -> float | None: ...

"""The float on the bench: its board, its raw readings, a jog of the motor, and the piston
transmitter's calibration. Used by `profiler bench` and by the pre-flight checks of a run on
the float (profiler.tools.preflight checks the inputs, this module the hardware).

Everything here drives a Hal that the caller has opened; it reads no wall clock (the HAL's
samples are the clock) and prints nothing: results come back as values, refusals as
BenchError (an InputError: exit status 2, nothing flown).
"""
from __future__ import annotations

import math
import re
import statistics
from dataclasses import dataclass

from common import yamlfile
from common.errors import InputError, Problem
from hal.types import Hal, Sample
from profiler.brain.config import FloatConfig, parse_config

SUPPORTED_FIRMWARE_MAJOR = 1   # firmware/profiler_io's major version this host speaks to


class BenchError(InputError):
    """A hardware check failed before anything was flown; `check` names which."""

    def __init__(self, check: str, message: str, where: str | None = None):
        self.check = check
        super().__init__(Problem(f"{check}: {message}", where))


@dataclass(frozen=True)
class BenchParams:
    """How the bench checks judge the hardware. Defaults with their reasons."""

    # air pressure from about 3000 m altitude to a deep low and a high: anything else is not the surface
    surface_pressure_pa: tuple[float, float] = (70_000.0, 110_000.0)
    readings_s: float = 0.5            # read this long for the sanity check, s
    min_present: float = 0.8           # share of samples that must carry both readings
    # a still float's depth spread (std) beyond this is not a sensor in order, m (Bar30: 2 mm)
    max_depth_noise_m: float = 0.05
    max_piston_noise_mm: float = 2.0   # ... its piston reading's, mm (§4.2: about 0.3 mm)
    jog_voltage_v: float = 6.0         # the bench move's voltage, V
    jog_s: float = 0.5                 # ... held this long each way, s: about 1.3 mm of travel at the
                                       # paper's 0.444 mm/s/V
    settle_s: float = 0.2              # at 0 V before a position is read, s
    min_follow: float = 0.4            # the piston must move at least this share of what the model expects
    stop_still_mm: float = 0.2         # driven, the reading moved less than this in half a second: an end stop, mm


@dataclass(frozen=True)
class Readings:
    """What a still float reports over a short while."""

    samples: int
    present: int
    depth_m: float | None           # median
    depth_std_m: float | None
    piston_mm: float | None
    piston_std_mm: float | None

    def raw(self, config: FloatConfig, surface_pa: float | None) -> tuple[float | None, float | None]:
        """(pressure Pa, transmitter ADC counts), undoing the configuration's conversions."""
        s = config.serial
        counts = None if self.piston_mm is None else \
            self.piston_mm * s.piston_counts_per_mm + s.piston_zero_counts
        pressure = None if self.depth_m is None or surface_pa is None else \
            surface_pa + self.depth_m * config.water_density_kg_m3 * s.gravity_m_s2
        return pressure, counts


@dataclass(frozen=True)
class Jog:
    voltage_v: float
    duration_s: float
    start_mm: float
    end_mm: float
    expected_mm: float

    @property
    def moved_mm(self) -> float:
        return self.end_mm - self.start_mm

    @property
    def follows(self) -> bool:
        return self.moved_mm * self.expected_mm > 0


def _samples(hal: Hal, duration_s: float, voltage_v: float = 0.0) -> list[Sample]:
    n = max(1, round(duration_s / hal.sample_period_s))
    out = []
    for _ in range(n):
        out.append(hal.read())
        hal.command(voltage_v)   # a command every sample: the board's watchdog wants one
    return out


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def read_readings(hal: Hal, duration_s: float) -> Readings:
    """Read at 0 V for duration_s (HAL time)."""
    samples = _samples(hal, duration_s)
    depths = [s.depth_m for s in samples if s.depth_m is not None and math.isfinite(s.depth_m)]
    pistons = [s.piston_mm for s in samples if s.piston_mm is not None and math.isfinite(s.piston_mm)]
    present = sum(1 for s in samples if s.depth_m is not None and s.piston_mm is not None)
    return Readings(len(samples), present, _median(depths),
                    statistics.pstdev(depths) if len(depths) > 1 else None,
                    _median(pistons), statistics.pstdev(pistons) if len(pistons) > 1 else None)


def _position(hal: Hal, duration_s: float) -> float | None:
    return _median([s.piston_mm for s in _samples(hal, duration_s) if s.piston_mm is not None])


def jog(hal: Hal, config: FloatConfig, voltage_v: float, params: BenchParams = BenchParams()) -> Jog:
    """Drive voltage_v for params.jog_s, then 0 V; where the piston was before and after."""
    start = _position(hal, params.settle_s)
    _samples(hal, params.jog_s, voltage_v)
    end = _position(hal, params.settle_s)
    if start is None or end is None:
        raise BenchError("bench move", "no piston reading during the move")
    return Jog(voltage_v, params.jog_s, start, end,
               config.actuator.gain_mm_per_s_per_v * voltage_v * params.jog_s)


def check_board(hal: Hal, config: FloatConfig, where: str, params: BenchParams = BenchParams()) -> list[str]:
    """The board's handshake and firmware, the surface pressure, the readings' sanity; lines
    saying what was found. BenchError when one is wrong."""
    info = getattr(hal, "info", None)
    lines = []
    if info is not None:
        major, minor = info.firmware_version >> 8, info.firmware_version & 0xFF
        if major != SUPPORTED_FIRMWARE_MAJOR:
            raise BenchError("firmware", f"version {major}.{minor}; this profiler speaks to "
                                         f"{SUPPORTED_FIRMWARE_MAJOR}.x: flash firmware/profiler_io", where)
        lines.append(f"board: firmware {major}.{minor}, limits {info.limit_low_counts}-{info.limit_high_counts} "
                     f"counts, watchdog {info.watchdog_ms} ms")
    surface = getattr(hal, "surface_pressure_pa", None)
    if surface is not None:
        low, high = params.surface_pressure_pa
        if not low <= surface <= high:
            raise BenchError("surface pressure", f"{surface:.0f} Pa is not a plausible air pressure at the "
                                                 f"surface ({low:.0f} to {high:.0f} Pa): start with the float at "
                                                 f"the surface, or set serial.surface_pressure_pa", where)
        lines.append(f"surface pressure: {surface:.0f} Pa")
    r = read_readings(hal, params.readings_s)
    if r.present < params.min_present * r.samples:
        raise BenchError("readings", f"only {r.present} of {r.samples} samples carry a depth and a piston "
                                     f"reading", where)
    lo, hi = config.actuator.travel_mm
    margin = config.safety.piston_range_margin_mm
    assert r.depth_m is not None and r.piston_mm is not None
    if not -config.safety.depth_range_margin_m <= r.depth_m <= config.limits.max_depth_m:
        raise BenchError("readings", f"depth {r.depth_m:.3f} m is out of range", where)
    if not lo - margin <= r.piston_mm <= hi + margin:
        raise BenchError("readings", f"piston {r.piston_mm:+.2f} mm is outside the travel [{lo:g}, {hi:g}] mm: "
                                     f"calibrate the transmitter (profiler bench --calibrate-piston)", where)
    if (r.depth_std_m or 0.0) > params.max_depth_noise_m:
        raise BenchError("readings", f"the depth reading spreads {r.depth_std_m:.3f} m on a still float", where)
    if (r.piston_std_mm or 0.0) > params.max_piston_noise_mm:
        raise BenchError("readings", f"the piston reading spreads {r.piston_std_mm:.2f} mm on a still piston", where)
    pressure, counts = r.raw(config, surface)
    lines.append(f"readings: depth {r.depth_m:+.3f} m (std {r.depth_std_m or 0:.4f} m"
                 + (f", {pressure:.0f} Pa" if pressure is not None else "") + f"), piston {r.piston_mm:+.2f} mm "
                 f"(std {r.piston_std_mm or 0:.2f} mm, {counts:.0f} counts), {r.present} of {r.samples} samples")
    return lines


def check_moves(hal: Hal, config: FloatConfig, where: str,
                params: BenchParams = BenchParams()) -> tuple[list[str], Jog]:
    """A short move away from the nearer end stop and back: the piston must follow."""
    position = _position(hal, params.settle_s)
    lo, hi = config.actuator.travel_mm
    sign = 1.0 if position is None or position < 0.5 * (lo + hi) else -1.0
    out = jog(hal, config, sign * params.jog_voltage_v, params)
    back = jog(hal, config, -sign * params.jog_voltage_v, params)
    line = (f"bench move: {out.voltage_v:+g} V for {out.duration_s:g} s moved the piston {out.moved_mm:+.2f} mm "
            f"(model {out.expected_mm:+.2f} mm), back {back.moved_mm:+.2f} mm")
    for j in (out, back):
        if not j.follows:
            raise BenchError("bench move", f"{j.voltage_v:+g} V moved the piston {j.moved_mm:+.2f} mm, against the "
                                           f"command (positive voltage must move it out): swap the motor's leads, "
                                           f"or the transmitter is reversed", where)
        if abs(j.moved_mm) < params.min_follow * abs(j.expected_mm):
            raise BenchError("bench move", f"{j.voltage_v:+g} V moved the piston only {j.moved_mm:+.2f} mm of the "
                                           f"{j.expected_mm:+.2f} mm the model expects: a stalled or unpowered motor",
                             where)
    return [line], out


@dataclass(frozen=True)
class TransmitterCalibration:
    zero_counts: float
    counts_per_mm: float
    low_counts: float
    high_counts: float


def _drive_to_stop(hal: Hal, voltage_v: float, timeout_s: float, params: BenchParams) -> float:
    """Drive until the reading stops changing (an end stop); the median reading there. Judged
    on the samples' own times, so that missing samples do not shorten the window."""
    half_s = 0.5
    history: list[tuple[float, float]] = []
    for s in _samples_until(hal, voltage_v, timeout_s):
        if s.piston_mm is None:
            continue
        history.append((s.t_s, s.piston_mm))
        t = s.t_s
        if t - history[0][0] < 2 * half_s:
            continue
        recent = [x for ts, x in history if ts > t - half_s]
        before = [x for ts, x in history if t - 2 * half_s < ts <= t - half_s]
        if len(recent) >= 5 and len(before) >= 5 and \
                abs(statistics.median(recent) - statistics.median(before)) < params.stop_still_mm:
            break
    position = _position(hal, params.settle_s)
    if position is None:
        raise BenchError("piston calibration", "no piston reading at the end stop")
    return position


def _samples_until(hal: Hal, voltage_v: float, timeout_s: float):
    n = max(1, round(timeout_s / hal.sample_period_s))
    for _ in range(n):
        sample = hal.read()
        hal.command(voltage_v)
        yield sample


def calibrate_transmitter(hal: Hal, config: FloatConfig, where: str,
                          params: BenchParams = BenchParams()) -> TransmitterCalibration:
    """Drive the piston to both mechanical end stops (actuator.travel_mm) and fit the
    transmitter's zero and slope to them. The board stops the motor at the limits it was
    configured with, so the HAL must have been opened with limits wider than the travel."""
    act = config.actuator
    lo, hi = act.travel_mm
    full_s = 1.5 * (hi - lo) / (act.gain_mm_per_s_per_v * params.jog_voltage_v)
    s = config.serial
    low_mm = _drive_to_stop(hal, -params.jog_voltage_v, full_s, params)
    high_mm = _drive_to_stop(hal, params.jog_voltage_v, full_s, params)
    low_c = low_mm * s.piston_counts_per_mm + s.piston_zero_counts
    high_c = high_mm * s.piston_counts_per_mm + s.piston_zero_counts
    if high_c - low_c < 1.0:
        raise BenchError("piston calibration", f"the reading went from {low_c:.0f} counts (driven in) to "
                                               f"{high_c:.0f} counts (driven out): it must grow outward; swap "
                                               f"the motor's leads or the transmitter's", where)
    per_mm = (high_c - low_c) / (hi - lo)
    zero = low_c - lo * per_mm
    # back to the middle, where the float is neutral-ish and a run may start
    mid = _position(hal, params.settle_s)
    if mid is not None:
        mid_mm = (mid * s.piston_counts_per_mm + s.piston_zero_counts - zero) / per_mm
        _samples(hal, abs(mid_mm) / (act.gain_mm_per_s_per_v * params.jog_voltage_v),
                 -math.copysign(params.jog_voltage_v, mid_mm))
        _samples(hal, params.settle_s)
    return TransmitterCalibration(zero, per_mm, low_c, high_c)


def wide_limits_mm(config: FloatConfig) -> tuple[float, float]:
    """A travel wide enough that the board's limits (counts) cover the whole ADC range's
    plausible part, for a transmitter whose calibration is not yet known."""
    s = config.serial
    return ((20 - s.piston_zero_counts) / s.piston_counts_per_mm,
            (1003 - s.piston_zero_counts) / s.piston_counts_per_mm)


_KEY = re.compile(r"^(?P<indent>\s*)(?P<key>[A-Za-z_][A-Za-z0-9_]*)\s*:(?P<rest>.*)$")


def with_serial_keys(text: str, file: str, values: dict[str, float]) -> str:
    """The float configuration's text with serial.<key>: value set for each of `values`: an
    existing key's value is replaced where it is written (comments and the rest kept), a
    missing one added to `serial:` (a block or a one-line flow mapping), or a new `serial:`
    block appended. The result is validated; InputError when the layout does not allow it."""
    lines = text.splitlines()
    for key, value in values.items():
        text_value = f"{value:.2f}" if key.endswith("counts") else f"{value:.4f}"
        doc, serial = _serial_block(lines, file)
        if doc is None or serial is None:
            lines += ["serial:", f"  {key}: {text_value}"]
        elif key in serial:
            _replace_value(lines, doc.keys[("serial", key)], key, text_value, file)
        else:
            _add_key(lines, doc.keys[("serial",)], key, text_value, file)
    out = "\n".join(lines) + "\n"
    parse_config(yamlfile.parse(out, file))
    return out


def _serial_block(lines: list[str], file: str) -> tuple[yamlfile.Document | None, dict | None]:
    """The configuration parsed (None when it is empty), and its `serial:` mapping (None when
    it has none)."""
    doc = yamlfile.parse("\n".join(lines) + "\n", file) if any(s.strip() for s in lines) else None
    data = doc.data if doc is not None and isinstance(doc.data, dict) else {}
    serial = data.get("serial")
    if serial is not None and not isinstance(serial, dict):
        raise InputError(doc.problem(("serial",), "serial: must be a mapping"))  # type: ignore[union-attr]
    return doc, serial


def _replace_value(lines: list[str], place: tuple[int, int], key: str, text_value: str, file: str) -> None:
    """serial.<key>'s value replaced where it is written."""
    line, column = place
    old = lines[line - 1]
    m = re.match(rf"^({key}\s*:\s*)([^#\s,}}]+)", old[column - 1:])
    if m is None:
        raise InputError(Problem(f"serial.{key}: set it by hand to {text_value}", file, line, column))
    lines[line - 1] = old[:column - 1] + m.group(1) + text_value + old[column - 1 + m.end():]


def _add_key(lines: list[str], place: tuple[int, int], key: str, text_value: str, file: str) -> None:
    """<key>: value added to the `serial:` written at `place`: inside its one-line flow
    mapping, or as the first line of its block, at its keys' indent."""
    line, column = place
    head = lines[line - 1]
    body = head[column - 1:].split("#")[0]
    if "{" in body and body.rstrip().endswith("}"):
        close = head.rindex("}", 0, column - 1 + len(body.rstrip()))
        inside = head[head.index("{", column - 1) + 1:close].strip()
        lines[line - 1] = head[:close].rstrip() + (", " if inside else "") + f"{key}: {text_value}" + head[close:]
    elif body.rstrip().endswith(":"):
        child = next((s for s in lines[line:] if s.strip() and not s.lstrip().startswith("#")), "")
        m = _KEY.match(child)
        indent = m.group("indent") if m and len(m.group("indent")) > column - 1 else " " * (column + 1)
        lines.insert(line, f"{indent}{key}: {text_value}")
    else:
        raise InputError(Problem(f"serial: add {key}: {text_value} by hand", file, line, column))


__all__ = ["BenchError", "BenchParams", "Jog", "Readings", "TransmitterCalibration", "calibrate_transmitter",
           "check_board", "check_moves", "jog", "read_readings", "wide_limits_mm",
           "with_serial_keys"]

"""The serial link's settings and the I/O board's calibration (float configuration key
`serial:`), and the conversions at the board's edge (SI inside):

- pressure -> depth: (p - p_surface) / (rho g), rho the water density of the float
  configuration (fresh water in the pool, sea water at sea), p_surface measured at start,
  before the dive, as the median of the first `surface_samples` readings (or a setting);
- piston ADC counts -> mm: (counts - piston_zero_counts) / piston_counts_per_mm;
- voltage -> PWM duty: u / supply_voltage_v, in basis points.

Pure: no port, no pyserial (hal.serial_hal is the driver).
"""
from __future__ import annotations

from pydantic import Field

from common.params import Params
from hal.wire import DUTY_FULL_SCALE

__all__ = ["STANDARD_GRAVITY_M_S2", "SerialParams", "counts_from_piston_mm", "depth_from_pressure",
           "duty_from_voltage", "piston_mm_from_counts", "voltage_from_duty"]

STANDARD_GRAVITY_M_S2 = 9.80665


class SerialParams(Params):
    """The serial link and the I/O board's calibration: float configuration key `serial:`."""

    baud_rate: int = Field(115200, gt=0, description="UART speed, baud (firmware/profiler_io/board.h)")
    connect_timeout_s: float = Field(
        5.0, gt=0, le=120, description="wait this long for the firmware at open, s: the Uno resets when its port "
                               "opens and its bootloader takes 1-2 s")
    missing_after_periods: float = Field(
        2.0, gt=1, le=10, description="a sample is missing when no telemetry came this many periods after the "
                                      "last (2: one period overdue; USB serial bridges deliver in bursts)")
    surface_samples: int = Field(
        25, ge=1, le=1000, description="readings averaged (median) at start for the surface pressure")
    surface_pressure_pa: float | None = Field(
        None, gt=30000, lt=300000, description="absolute pressure at the surface, Pa; null: measured at start")
    gravity_m_s2: float = Field(STANDARD_GRAVITY_M_S2, gt=9.7, lt=9.9, description="g, m/s² (standard gravity)")
    piston_zero_counts: float = Field(
        512.0, ge=0, le=1023, description="ADC counts at piston 0 mm (nominal: 0.5-4.5 V over the travel)")
    piston_counts_per_mm: float = Field(
        16.4, gt=0, description="ADC counts per mm, + = out (nominal: 820 counts over 50 mm)")
    supply_voltage_v: float = Field(
        14.0, gt=0, description="motor supply, V: duty = voltage / supply (§2: 14 V)")
    watchdog_s: float = Field(
        0.5, ge=0.1, le=10, description="the firmware's watchdog, s (docs/design.md, Safety: 0.5 s)")
    full_travel_s: float = Field(
        12.0, gt=0, le=60, description="open-loop failsafe drive time when the position sensor fails, s")
    reconnect_interval_s: float = Field(0.5, gt=0, le=60, description="try to reopen a lost port this often, s")
    link_lost_s: float = Field(
        30.0, gt=0, le=600, description="raise LinkLost after no valid telemetry for this long, s")
    write_timeout_s: float = Field(
        0.05, gt=0, le=10, description="give up a write after this long, s (counted, not raised)")
    max_backlog_frames: int = Field(
        25, ge=1, description="queued telemetry beyond this is dropped as late (the loop fell behind)")
    clock_slack_s: float = Field(
        1.0, gt=0, le=60, description="the board's clock may run this far ahead of what the host's clock and the "
                                      "sequence numbers explain before a frame is a clock jump (a fault), s")
    max_clock_rate: float = Field(
        10.0, ge=1, le=100, description="the board's clock may run at most this many times faster than the host's "
                                        "(a board that runs on alone while the host is stalled)")


def depth_from_pressure(pressure_pa: float, surface_pa: float, density_kg_m3: float,
                        gravity_m_s2: float = STANDARD_GRAVITY_M_S2) -> float:
    """Depth, m (positive down), of an absolute pressure reading."""
    return (pressure_pa - surface_pa) / (density_kg_m3 * gravity_m_s2)


def piston_mm_from_counts(counts: float, zero_counts: float, counts_per_mm: float) -> float:
    return (counts - zero_counts) / counts_per_mm


def counts_from_piston_mm(piston_mm: float, zero_counts: float, counts_per_mm: float) -> int:
    return min(1023, max(0, round(zero_counts + piston_mm * counts_per_mm)))


def duty_from_voltage(voltage_v: float, supply_v: float) -> int:
    """PWM duty in basis points (±10000) for a motor voltage, V."""
    return max(-DUTY_FULL_SCALE, min(DUTY_FULL_SCALE, round(voltage_v / supply_v * DUTY_FULL_SCALE)))


def voltage_from_duty(duty_bp: int, supply_v: float) -> float:
    return duty_bp / DUTY_FULL_SCALE * supply_v

"""The serial link's conversions (hal.serial_params): counts, pressure, duty and voltage."""
import pytest

from hal.serial_params import (
    counts_from_piston_mm,
    depth_from_pressure,
    duty_from_voltage,
    piston_mm_from_counts,
    voltage_from_duty,
)


def test_conversions():
    assert depth_from_pressure(101325 + 9780.0, 101325, 997.0) == pytest.approx(9780.0 / (997 * 9.80665))
    assert depth_from_pressure(101325 + 10_000, 101325, 1025.0) < depth_from_pressure(101325 + 10_000, 101325, 997.0)
    assert counts_from_piston_mm(-25, 512, 16.4) == 102 and counts_from_piston_mm(25, 512, 16.4) == 922
    assert counts_from_piston_mm(100, 512, 16.4) == 1023
    assert piston_mm_from_counts(922, 512, 16.4) == pytest.approx(25.0)
    assert duty_from_voltage(10.0, 14.0) == 7143  # docs/design.md#signs-and-units: 10 V = 71.4 % PWM
    assert duty_from_voltage(-20.0, 14.0) == -10000
    assert voltage_from_duty(-5000, 14.0) == -7.0

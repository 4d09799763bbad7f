"""SimHal (the HAL as the clock), the simulated sensors and the reading faults."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hal import Hal, HalError, Sample, Truth
from sim.plant import IdentifiedPlant
from sim.plant_file import PlantConfig
from sim.simhal import SimHal

QUIET = {"depth_noise_m": 0.0, "depth_resolution_m": 0.0, "piston_noise_mm": 0.0}


def hal(seed: int = 0, **keys) -> SimHal:
    return SimHal(PlantConfig.model_validate(keys), seed=seed)


def reads(h: SimHal, n: int, voltage_v: float | None = None) -> list[tuple[Sample, Truth]]:
    out = []
    for _ in range(n):
        out.append((h.read(), h.truth()))
        if voltage_v is not None:
            h.command(voltage_v)
    return out


# --------------------------------------------------------------------------- clock

def test_simhal_is_a_hal():
    with hal() as h:
        assert isinstance(h, Hal)


def test_first_read_is_the_initial_state_at_zero_then_one_period_each():
    h = hal(sensors={"rate_hz": 50, **QUIET}, initial={"depth_m": 1.5, "piston_mm": 2.0})
    assert h.sample_period_s == 1 / 50
    first = h.read()
    assert first.t_s == 0.0 and not first.missing
    assert first.depth_m == 1.5 and first.piston_mm == 2.0
    assert h.truth() == Truth(0.0, 1.5, 0.0, 2.0, 0.0)
    for k in range(1, 5001):
        s = h.read()
        assert s.t_s == k * (1 / 50)   # counted, not accumulated
    t = h.truth()
    assert t.t_s == s.t_s and t.depth_m == s.depth_m and t.piston_mm == s.piston_mm


def test_other_rate():
    h = hal(sensors={"rate_hz": 10})
    assert h.sample_period_s == 0.1
    assert [h.read().t_s for _ in range(4)] == [0.0, 0.1, 0.2, 0.30000000000000004]


def test_command_applies_over_the_next_period():
    config = PlantConfig.model_validate({"initial": {"depth_m": 2.0}})
    h = SimHal(config)
    p = IdentifiedPlant(config)
    h.read()
    h.command(5.0)
    h.read()
    expected = p.step(p.initial_state(), 5.0, 0.02)
    assert h.truth().piston_mm == expected.piston_mm and h.truth().depth_m == expected.depth_m
    h.read()   # the voltage is held until the next command
    assert h.truth().piston_mm == p.step(expected, 5.0, 0.02).piston_mm


def test_initial_voltage_is_zero():
    h = hal(initial={"depth_m": 2.0, "piston_mm": 3.0})
    for _ in range(100):
        h.read()
    assert h.truth().piston_mm == 3.0 and h.truth().depth_m < 2.0


def test_command_is_clamped_and_rejects_non_finite():
    a, b = hal(initial={"depth_m": 2.0}), hal(initial={"depth_m": 2.0})
    a.read(), b.read()
    a.command(100.0)
    b.command(14.0)
    assert a.read() == b.read() and a.truth() == b.truth()
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(ValueError, match="voltage_v"):
            a.command(bad)


def test_failsafe_drives_to_full_buoyancy_and_surfaces():
    h = hal(initial={"depth_m": 3.0, "piston_mm": -20.0})
    h.read()
    h.command(-14.0)
    h.failsafe()
    h.command(-14.0)   # ignored from now on
    for _ in range(50 * 120):
        h.read()
    t = h.truth()
    assert t.piston_mm == 25.0 and t.depth_m == 0.0 and t.velocity_m_s == 0.0


def test_close_is_idempotent_and_the_context_manager_closes():
    with hal() as h:
        h.read()
    h.close()
    h.close()
    with pytest.raises(HalError):
        h.read()
    with pytest.raises(HalError):
        h.command(1.0)
    h.failsafe()   # never raises


def test_truth_reports_the_neutral_position_with_drift_and_leak():
    h = hal(neutral_offset_mm=1.0, neutral_drift_mm_per_m=0.5, initial={"depth_m": 2.0, "piston_mm": 2.0},
            faults=({"kind": "leak", "at_s": 1.0, "rate_mm_per_min": 6.0},))
    samples = reads(h, 151)
    for s, t in samples:
        leak = max(0.0, t.t_s - 1.0) * 0.1
        assert t.t_s == s.t_s
        assert t.neutral_piston_mm == pytest.approx(1.0 + 0.5 * t.depth_m + leak, abs=1e-12)


# --------------------------------------------------------------------------- noise

def test_noise_statistics():
    h = hal(sensors={"depth_noise_m": 0.002, "depth_resolution_m": 0.0, "piston_noise_mm": 0.3},
            initial={"depth_m": 2.5})          # neutral and at rest: the truth does not move
    samples = [h.read() for _ in range(20000)]
    d = np.array([s.depth_m for s in samples]) - 2.5
    x = np.array([s.piston_mm for s in samples])
    assert abs(d.mean()) < 4 * 0.002 / math.sqrt(len(d))
    assert d.std() == pytest.approx(0.002, rel=0.03)
    assert abs(x.mean()) < 4 * 0.3 / math.sqrt(len(x))
    assert x.std() == pytest.approx(0.3, rel=0.03)
    assert abs(np.corrcoef(d, x)[0, 1]) < 0.05


def test_quantisation():
    h = hal(initial={"depth_m": 2.5013})       # default noise 2 mm, resolution 2 mm
    d = np.array([h.read().depth_m for _ in range(20000)])
    steps = d / 0.002
    assert np.allclose(steps, np.round(steps), atol=1e-9, rtol=0)
    assert d.std() == pytest.approx(math.sqrt(0.002**2 + 0.002**2 / 12), rel=0.05)
    assert d.mean() == pytest.approx(2.5013, abs=1e-4)   # noise dithers the quantiser
    quiet = hal(sensors={"depth_noise_m": 0.0, "depth_resolution_m": 0.002}, initial={"depth_m": 2.5013})
    assert quiet.read().depth_m == pytest.approx(2.502, abs=1e-12)


def test_same_seed_same_samples_different_seed_different():
    def run(seed):
        h = hal(seed=seed, initial={"depth_m": 2.0})
        out = []
        for k in range(3000):   # more than one batch of normals
            out.append(h.read())
            h.command(math.sin(k / 50.0) * 10.0)
        return out
    a, b, c = run(7), run(7), run(8)
    assert a == b
    assert a != c
    assert [s.t_s for s in a] == [s.t_s for s in c]


# --------------------------------------------------------------------------- reading faults

def moving(faults, **keys) -> SimHal:
    """A quiet float rising from 2 m with the piston moving out at 2 V."""
    h = hal(sensors=QUIET, initial={"depth_m": 2.0, "piston_mm": 5.0}, faults=faults, **keys)
    return h


def test_depth_dropout():
    h = moving(({"kind": "depth_dropout", "at_s": 1.0, "duration_s": 0.5},))
    for s, t in reads(h, 100, 2.0):
        if 1.0 - 1e-9 <= s.t_s < 1.5 - 1e-9:
            assert s.depth_m is None and s.piston_mm == t.piston_mm and not s.missing
        else:
            assert s.depth_m == t.depth_m


def test_depth_frozen():
    h = moving(({"kind": "depth_frozen", "at_s": 1.0},))
    samples = reads(h, 200, 2.0)
    before = samples[49][0]
    assert before.t_s == pytest.approx(0.98)
    for s, t in samples[50:]:
        assert s.depth_m == before.depth_m
    assert samples[-1][1].depth_m < before.depth_m - 0.01   # the float did move


def test_depth_spike_is_one_sample():
    h = moving(({"kind": "depth_spike", "at_s": 1.0, "magnitude_m": 1.0},))
    off = [(s.t_s, s.depth_m - t.depth_m) for s, t in reads(h, 100, 2.0) if s.depth_m != t.depth_m]
    assert len(off) == 1
    assert off[0][0] == 50 * 0.02 and off[0][1] == pytest.approx(1.0, abs=1e-12)


def test_depth_drift():
    h = moving(({"kind": "depth_drift", "at_s": 1.0, "rate_m_per_s": 0.01},))
    for s, t in reads(h, 200, 2.0):
        assert s.depth_m - t.depth_m == pytest.approx(max(0.0, s.t_s - 1.0) * 0.01, abs=1e-12)


def test_piston_frozen():
    h = moving(({"kind": "piston_frozen", "at_s": 1.0, "duration_s": 1.0},))
    samples = reads(h, 150, 2.0)
    stuck = samples[49][0].piston_mm
    for s, t in samples[50:100]:
        assert s.piston_mm == stuck and s.depth_m == t.depth_m
    assert samples[99][1].piston_mm > stuck + 0.5          # the real piston moved on
    for s, t in samples[100:]:
        assert s.piston_mm == t.piston_mm


def test_piston_stall():
    h = moving(({"kind": "piston_stall", "at_s": 1.0},))
    samples = reads(h, 150, 5.0)
    stalled = samples[50][1].piston_mm
    assert stalled > 5.0
    assert all(t.piston_mm == stalled and s.piston_mm == stalled for s, t in samples[50:])


def test_leak():
    h = moving(({"kind": "leak", "at_s": 1.0, "rate_mm_per_min": 0.5},))
    for s, t in reads(h, 200):
        assert t.neutral_piston_mm == pytest.approx(max(0.0, t.t_s - 1.0) * 0.5 / 60, abs=1e-12)


def test_link_silence_and_fault_times_on_the_tick():
    # 0.3 and 0.4 are not exact in binary; the silence is exactly ticks 15..19.
    h = moving(({"kind": "link_silence", "at_s": 0.3, "duration_s": 0.1},))
    samples = reads(h, 40, 2.0)
    missing = [k for k, (s, _) in enumerate(samples) if s.missing]
    assert missing == [15, 16, 17, 18, 19]
    for k in missing:
        s, t = samples[k]
        assert s == Sample(k * 0.02, None, None, missing=True)
    assert samples[19][1].piston_mm > samples[15][1].piston_mm   # the world goes on
    assert samples[20][0].depth_m == samples[20][1].depth_m


def test_permanent_dropout_and_overlapping_faults():
    h = moving(({"kind": "depth_dropout", "at_s": 0.5},
                {"kind": "link_silence", "at_s": 1.0, "duration_s": 0.2},
                {"kind": "piston_frozen", "at_s": 0.8}))
    samples = reads(h, 100, 2.0)
    assert all(s.depth_m is None for s, _ in samples[25:])
    assert all(s.missing for s, _ in samples[50:60]) and not samples[60][0].missing
    assert samples[60][0].piston_mm == samples[39][0].piston_mm


def test_faults_do_not_shift_the_noise_of_later_samples():
    base = hal(seed=5, initial={"depth_m": 2.0})
    faulty = hal(seed=5, initial={"depth_m": 2.0},
                 faults=({"kind": "link_silence", "at_s": 0.1, "duration_s": 0.5},
                         {"kind": "depth_spike", "at_s": 0.2, "magnitude_m": 3.0}))
    a = [base.read() for _ in range(100)]
    b = [faulty.read() for _ in range(100)]
    assert a[:5] == b[:5] and a[30:] == b[30:]

"""Simulated sensors: noise, quantisation and the reading faults of docs/faults.md.

    depth reading  = round((z + N(0, depth_noise_m) + drift bias) / res) * res   (res 0: none)
    piston reading = x + N(0, piston_noise_mm)

Normals come in batches from a seeded numpy Generator: the readings are a deterministic
function of the seed, and two normals are drawn per sample whatever the faults, so a fault
does not shift the noise of the samples after it.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from common.model_params import SensorParams
from hal.types import Sample, make_record
from sim.faults import (DepthDrift, DepthDropout, DepthFrozen, DepthSpike, InjectedFault, LinkSilence, PistonFrozen,
                        PistonNoiseBurst, SampleCorrupt)

_BATCH = 4096  # normals per draw; even, so that each sample's pair comes from one batch


def _of_kind(faults: Sequence[InjectedFault], kind: type) -> list:
    """The faults of one kind, in their order."""
    return [f for f in faults if isinstance(f, kind)]


class Sensors:
    """Turns the true depth (m) and piston position (mm) into a Sample."""

    def __init__(self, params: SensorParams, faults: Sequence[InjectedFault], rng: np.random.Generator,
                 fault_rng: np.random.Generator | None = None):
        self._rng = rng
        self._depth_noise_m = params.depth_noise_m
        self._resolution_m = params.depth_resolution_m
        self._piston_noise_mm = params.piston_noise_mm
        self._normals: list[float] = []
        self._next = 0
        self._dropouts = _of_kind(faults, DepthDropout)
        self._depth_frozen = _of_kind(faults, DepthFrozen)
        self._spikes = _of_kind(faults, DepthSpike)
        self._drifts = _of_kind(faults, DepthDrift)
        self._piston_frozen = _of_kind(faults, PistonFrozen)
        self._silences = _of_kind(faults, LinkSilence)
        self._bursts = _of_kind(faults, PistonNoiseBurst)
        self._corrupt = _of_kind(faults, SampleCorrupt)
        # A burst's noise comes from a stream of its own, so the other noise stays the same.
        self._burst_rng = fault_rng if fault_rng is not None else np.random.default_rng(1)
        self._faulty = any((self._dropouts, self._depth_frozen, self._spikes, self._drifts,
                            self._piston_frozen, self._silences, self._bursts, self._corrupt))
        self._spent_spikes: set[int] = set()
        self._held: dict[int, float] = {}          # id(fault) -> frozen reading
        self._last_depth_m: float | None = None    # last depth reading that was not None
        self._last_piston_mm: float | None = None

    def _pair(self) -> tuple[float, float]:
        i = self._next
        if i >= len(self._normals):
            self._normals = self._rng.standard_normal(_BATCH).tolist()
            i = 0
        self._next = i + 2
        return self._normals[i], self._normals[i + 1]

    def measure(self, t_s: float, depth_m: float, piston_mm: float) -> Sample:
        """The sample at time t_s (s) of a float at true depth_m (m) and piston_mm (mm)."""
        n_depth, n_piston = self._pair()
        d_m = depth_m + self._depth_noise_m * n_depth
        p_mm = piston_mm + self._piston_noise_mm * n_piston
        if not self._faulty:
            if self._resolution_m > 0.0:
                d_m = round(d_m / self._resolution_m) * self._resolution_m
            return make_record(Sample, (t_s, d_m, p_mm, False, None))
        return self._faulty_sample(t_s, d_m, p_mm)

    def _faulty_sample(self, t_s: float, d_m: float, p_mm: float) -> Sample:
        # The sensor keeps reading during a link silence (its frozen and last values move
        # on); the silence only hides the sample.
        for f in self._drifts:
            if f.active(t_s):
                d_m += f.rate_m_per_s * (t_s - f.at_s)
        if self._resolution_m > 0.0:
            d_m = round(d_m / self._resolution_m) * self._resolution_m
        for i, f in enumerate(self._spikes):
            if i not in self._spent_spikes and f.active(t_s):
                # Exactly one sample: the first at or after at_s, delivered or not.
                self._spent_spikes.add(i)
                d_m += f.magnitude_m
        depth_reading: float | None = self._hold(self._depth_frozen, t_s, d_m, self._last_depth_m)
        for f in self._bursts:
            if f.active(t_s):
                p_mm += f.std_mm * float(self._burst_rng.standard_normal())
        p_mm = self._hold(self._piston_frozen, t_s, p_mm, self._last_piston_mm)
        if any(f.active(t_s) for f in self._dropouts):
            depth_reading = None
        if depth_reading is not None:
            self._last_depth_m = depth_reading
        self._last_piston_mm = p_mm
        if any(f.active(t_s) for f in self._silences):
            return Sample(t_s, None, None, missing=True)
        if any(f.active(t_s) for f in self._corrupt):
            return Sample(t_s, math.nan, math.nan)
        return Sample(t_s, depth_reading, p_mm)

    def _hold(self, faults: list, t_s: float, value: float, last: float | None) -> float:
        """value, or the reading held by an active frozen fault (its last reading before at_s,
        or the current one if there was none)."""
        for f in faults:
            key = id(f)
            if f.active(t_s):
                if key not in self._held:
                    self._held[key] = value if last is None else last
                return self._held[key]
            self._held.pop(key, None)
        return value


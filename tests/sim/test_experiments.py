"""The paper's experiments (sim.experiments): the identification of the physical plant returns eq. 9
and 10, the identified model fits it, and fit_pct is MATLAB's."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sim.experiments import (
    EXPERIMENT_1_VOLTAGES_V,
    EXPERIMENT_2_STEPS_MM,
    experiment_1,
    experiment_2,
    fit_pct,
    identified_body,
    identified_piston,
    identify_first_order,
)
from tests.sim.test_physical import K_B, K_X, TAU_B, TAU_X, config


def test_papers_identification_of_the_physical_plant_returns_eq9_and_eq10():
    c = config()
    trials_1 = [experiment_1(c, u) for u in EXPERIMENT_1_VOLTAGES_V]
    k_x, tau_x = identify_first_order(trials_1, "piston", (0.4, 0.1))
    assert k_x == pytest.approx(K_X, rel=1e-6) and tau_x == pytest.approx(TAU_X, rel=1e-6)
    trials_2 = [experiment_2(c, x) for x in EXPERIMENT_2_STEPS_MM]
    k_b, tau_b = identify_first_order(trials_2, "body", (0.01, 5.0))
    assert k_b == pytest.approx(K_B, rel=2e-3) and tau_b == pytest.approx(TAU_B, rel=2e-3)


def test_identified_model_fits_the_physical_plant_over_the_papers_experiments():
    # The numbers quoted from benchmarks/physical_vs_identified.py, with a margin.
    c = config()
    for u in EXPERIMENT_1_VOLTAGES_V:      # float at the surface: no pressure load, eq. 3 is eq. 9
        tr = experiment_1(c, u)
        v, x = identified_piston(tr)
        assert fit_pct(tr.velocity, v) > 99.99 and fit_pct(tr.position, x) > 99.99
    fits_w, fits_z = [], []
    for step in EXPERIMENT_2_STEPS_MM:
        tr = experiment_2(c, step)
        w, z = identified_body(tr)
        fits_w.append(fit_pct(tr.velocity, w))
        fits_z.append(fit_pct(tr.position, z))
    assert min(fits_w) > 65.0 and np.mean(fits_w) > 80.0    # 67.9-89.2 %, mean 81.6 %
    assert min(fits_z) > 78.0 and np.mean(fits_z) > 90.0    # 80.5-98.1 %, mean 91.2 %


def test_fit_pct_is_matlabs_normalised_rms_fit():
    y = np.array([0.0, 1.0, 2.0, 3.0])
    assert fit_pct(y, y) == 100.0
    assert fit_pct(y, np.full(4, y.mean())) == 0.0
    assert fit_pct(y, y + 0.5) == pytest.approx(100 * (1 - 1.0 / math.sqrt(5.0)))

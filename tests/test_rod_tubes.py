"""The long tube of the rod (Sec. 3): tension balance and the bulb radius at large ℓ.

A tube of radius R_t pulled out of a vesicle carries the force F = 2πκ/R_t, i.e.
f R_t → 1/2 with f = F R0/(4πκ), and the bulb it leaves behind tends to the sphere of the
whole volume, radius v^{1/3}, as the tube's own volume πR_t²L ∝ 1/L vanishes.  Both
approach their limit algebraically in ℓ.  Measured on the one-tube branch at v = 0.7,
ℓ = 6, 7, 8, 9 (N = 120, and N = 240 in brackets):

* bulb radius ρ_max = R∞ − A/(ℓ − ℓ0): R∞/v^{1/3} − 1 = +2.3e-3 (−4e-4), ℓ0 = 2.55
  (2.64), residuals ≤ 2e-4 (8e-5); an exponential v^{1/3} − ρ_max ∝ e^{−kℓ} misses
  the same four points by ~2e-3, ten times more;
* f R_t = L + B/(ℓ − ℓ0) with the bulb's ℓ0: L = 0.4970 (0.4996), residuals ≤ 1.6e-3
  (4e-4), f R_t − 1/2 = 0.042, 0.032, 0.027, 0.020.

The tolerances are a few times these N = 120 numbers.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import curve_fit

from vesicle.filaments import rod
from vesicle.model.dynamics import Problem

V = 0.7
ELLS = np.array([6.0, 7.0, 8.0, 9.0])
N = 120


@pytest.fixture(scope="module")
def long_tubes():
    rows = []
    for ell in ELLS:
        res = rod.relax_rod(Problem(mode="area_volume", v=V, rod=float(ell)), "asymmetric", n=N)
        assert res.converged, res.message
        rows.append(rod.analyse(res))
    return rows


def _algebraic(ell, limit, amplitude, ell0):
    return limit - amplitude / (ell - ell0)


def test_one_tube_at_every_length(long_tubes):
    assert [a["morphology"] for a in long_tubes] == ["asymmetric_protrusion"] * len(ELLS)


def test_bulb_radius_tends_to_the_sphere_of_the_whole_volume(long_tubes):
    """ρ_max → v^{1/3} as A/(ℓ − ℓ0): the limit of the three-parameter fit within 1 %,
    the fit four times tighter than an exponential in ℓ."""
    bulb = np.array([a["bulb_radius"] for a in long_tubes])
    sphere = V ** (1.0 / 3.0)
    assert np.all(np.diff(bulb) > 0) and np.all(bulb < sphere)
    (limit, amplitude, ell0), _ = curve_fit(_algebraic, ELLS, bulb, p0=(sphere, 0.5, 2.5))
    assert limit == pytest.approx(sphere, rel=0.01)
    assert amplitude > 0 and 1.0 < ell0 < 4.0
    miss = np.max(np.abs(bulb - _algebraic(ELLS, limit, amplitude, ell0)))
    assert miss < 1e-3
    log_gap = np.log(sphere - bulb)
    exp_miss = np.max(
        np.abs(np.exp(np.polyval(np.polyfit(ELLS, log_gap, 1), ELLS)) - (sphere - bulb))
    )
    assert exp_miss > 4.0 * miss


def test_tube_tension_balance(long_tubes):
    """f R_t − 1/2 positive and shrinking with ℓ; linear in 1/(ℓ − ℓ0) (ℓ0 from the bulb)
    towards a limit within 0.01 of 1/2."""
    bulb = np.array([a["bulb_radius"] for a in long_tubes])
    f_rt = np.array([a["force"] * a["tube_radius"] for a in long_tubes])
    excess = f_rt - 0.5
    assert np.all(excess > 0) and np.all(np.diff(excess) < 0)
    (_, _, ell0), _ = curve_fit(_algebraic, ELLS, bulb, p0=(V ** (1 / 3), 0.5, 2.5))
    x = 1.0 / (ELLS - ell0)
    slope, limit = np.polyfit(x, f_rt, 1)
    assert slope > 0
    assert limit == pytest.approx(0.5, abs=0.01)
    assert np.max(np.abs(f_rt - (slope * x + limit))) < 5e-3

"""Geometric limits: capped cylinder, bulb and tube, ring limits (Secs. 3 and 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from vesicle.errors import ParameterError
from vesicle.model.limits import (
    V_TWO_SPHERES,
    bulb_and_tube,
    capped_cylinder,
    capped_cylinder_ell,
    check_ring_radius,
    check_rod_length,
    ring_limits,
    rod_feasibility,
    rod_length_max,
    two_caps,
    two_caps_shape,
)

FOUR_PI = 4.0 * math.pi


def revolution_area_volume(rho, z):
    """Area and volume of the surface of revolution of a polyline (frusta, exact for it)."""
    drho, dz = np.diff(rho), np.diff(z)
    s = np.hypot(drho, dz)
    area = np.sum(math.pi * (rho[1:] + rho[:-1]) * s)
    vol = np.sum(math.pi * np.abs(dz) * (rho[1:] ** 2 + rho[1:] * rho[:-1] + rho[:-1] ** 2) / 3)
    return area, vol


def cubic_roots(v):
    """Roots of 3x - x^3 = 2v in [0, 1] and [1, sqrt 2] by bisection (or None)."""
    g = lambda x: 3 * x - x**3 - 2 * v  # noqa: E731
    lo = brentq(g, 0.0, 1.0, xtol=1e-15) if v < 1 else 1.0
    hi = None
    if v >= V_TWO_SPHERES:
        hi = brentq(g, 1.0, math.sqrt(2.0), xtol=1e-15) if v < 1 else 1.0
    return lo, hi


# ----------------------------------------------------------------------------- capped cylinder


@pytest.mark.parametrize("ell", [2.0, 2.5, 3.0, 4.6, 10.0, 100.0])
def test_capped_cylinder_area_volume(ell):
    r, v = capped_cylinder(ell)
    cyl = ell - 2 * r
    assert cyl >= -1e-15
    area = 4 * math.pi * r**2 + 2 * math.pi * r * cyl
    vol = 4 * math.pi * r**3 / 3 + math.pi * r**2 * cyl
    assert area == pytest.approx(FOUR_PI, rel=1e-14)
    assert vol / (FOUR_PI / 3) == pytest.approx(v, rel=1e-13)


def test_capped_cylinder_sphere():
    assert capped_cylinder(2.0) == (1.0, 1.0)
    assert capped_cylinder_ell(1.0) == 2.0


@pytest.mark.parametrize("v", [1e-6, 0.1, 0.5, 0.6, 0.7, 0.8, 0.9, 0.99, 0.999999])
def test_capped_cylinder_inverse(v):
    ell = capped_cylinder_ell(v)
    assert ell >= 2.0
    assert capped_cylinder(ell)[1] == pytest.approx(v, rel=1e-12)
    ref = brentq(lambda x: 3 / x - 4 / x**3 - v, 2.0, 1e7, xtol=1e-14, rtol=1e-15)
    assert ell == pytest.approx(ref, rel=1e-9)


def test_capped_cylinder_monotone():
    vs = np.linspace(0.05, 1.0, 50)
    ells = [capped_cylinder_ell(v) for v in vs]
    assert np.all(np.diff(ells) < 0)


# ----------------------------------------------------------------------------- bulb and tube


@pytest.mark.parametrize("v,ellp", [(0.7, 5.0), (0.5, 20.0), (1.0, 3.0)])
def test_bulb_and_tube_area(v, ellp):
    rb, rt = bulb_and_tube(v, ellp)
    assert 4 * math.pi * rb**3 / 3 == pytest.approx(FOUR_PI * v / 3, rel=1e-14)
    assert 4 * math.pi * rb**2 + 2 * math.pi * rt * ellp == pytest.approx(FOUR_PI, rel=1e-14)


# ----------------------------------------------------------------------------- ring limits


@pytest.mark.parametrize("v", [0.01, 0.3, 0.6, 0.7, V_TWO_SPHERES, 0.75, 0.8, 0.9, 0.99, 1.0])
def test_ring_limits_against_bisection(v):
    r_min, r_max = ring_limits(v)
    lo, hi = cubic_roots(v)
    assert r_max == pytest.approx(math.sqrt(2 - lo**2), rel=1e-12, abs=1e-12)
    if hi is None:
        assert r_min == 0.0
    else:
        assert r_min == pytest.approx(math.sqrt(max(2 - hi**2, 0.0)), rel=1e-7, abs=1e-7)
    assert 0.0 <= r_min <= 1.0 <= r_max < math.sqrt(2)


def test_ring_limits_special_values():
    assert ring_limits(1.0) == (1.0, 1.0)
    assert ring_limits(V_TWO_SPHERES)[0] == 0.0
    assert ring_limits(0.7)[0] == 0.0
    assert ring_limits(1e-12)[1] == pytest.approx(math.sqrt(2), rel=1e-12)
    # continuity at v = 1/sqrt 2 from above
    assert ring_limits(V_TWO_SPHERES + 1e-8)[0] < 1e-3
    # near the sphere the two limits close in on r = 1
    a, b = ring_limits(1 - 1e-10)
    assert abs(a - 1) < 1e-4 and abs(b - 1) < 1e-4


def test_ring_limits_monotone():
    vs = np.linspace(0.72, 1.0, 30)
    lims = np.array([ring_limits(v) for v in vs])
    assert np.all(np.diff(lims[:, 0]) > 0) and np.all(np.diff(lims[:, 1]) < 0)


@pytest.mark.parametrize(
    "v,which",
    [
        (0.05, "max"),
        (0.5, "max"),
        (0.7, "r_max"),
        (0.8, "max"),
        (0.8, "min"),
        (V_TWO_SPHERES, "min"),
        (0.95, "r_min"),
        (1.0, "min"),
        (1.0, "max"),
    ],
)
def test_two_caps_shape_area_and_volume(v, which):
    rho, z = two_caps_shape(v, which, n=4001)
    assert rho[0] == 0 and rho[-1] == pytest.approx(0, abs=1e-12)
    assert z[0] == pytest.approx(-z[-1], abs=1e-15)
    area, vol = revolution_area_volume(rho, z)
    assert area == pytest.approx(FOUR_PI, rel=1e-6)
    assert vol / (FOUR_PI / 3) == pytest.approx(v, rel=1e-6)
    # the ring is at the equator and has the limiting radius
    r_min, r_max = ring_limits(v)
    eq = int(np.argmin(np.abs(z)))
    assert z[eq] == 0.0
    assert rho[eq] == pytest.approx(r_max if "max" in which else r_min, abs=1e-14)
    # every point lies on one of the two spheres
    caps = two_caps(v, which)
    upper = z >= 0
    dist = np.where(upper, np.hypot(rho, z - caps.d), np.hypot(rho, z + caps.d))
    np.testing.assert_allclose(dist, caps.R, rtol=1e-12)


@pytest.mark.parametrize("v,which", [(0.3, "max"), (0.8, "min"), (0.8, "max"), (0.9, "min")])
def test_two_caps_spherical_cap_formulas(v, which):
    c = two_caps(v, which)
    h = c.R + c.d
    area = 2 * (2 * math.pi * c.R * h)
    vol = 2 * (math.pi * h**2 * (3 * c.R - h) / 3)
    assert area == pytest.approx(FOUR_PI, rel=1e-13)
    assert vol / (FOUR_PI / 3) == pytest.approx(v, rel=1e-12)
    assert c.r == pytest.approx(math.sqrt(c.R**2 - c.d**2), rel=1e-12)
    assert (c.d <= 0) == (which == "max")


def test_two_touching_spheres():
    c = two_caps(V_TWO_SPHERES, "min")
    radius = c.R
    assert radius == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert c.d == pytest.approx(1 / math.sqrt(2), rel=1e-7)
    assert c.r == pytest.approx(0.0, abs=1e-7)


# ----------------------------------------------------------------------------- checks


def test_check_ring_radius():
    r_min, r_max = ring_limits(0.8)
    assert check_ring_radius(0.8, 1.0) == 1.0
    assert check_ring_radius(0.8, r_min) == r_min
    assert check_ring_radius(0.8, r_max) == r_max
    for bad in (r_min - 1e-6, r_max + 1e-6, 2.0, -0.1, math.nan):
        with pytest.raises(ParameterError) as exc:
            check_ring_radius(0.8, bad)
        assert exc.value.name == "r"
    with pytest.raises(ParameterError) as exc:
        check_ring_radius(0.8, 1.5)
    assert f"{r_max:.6g}" in str(exc.value) and f"{r_min:.6g}" in str(exc.value)
    assert check_ring_radius(0.7, 0.0) == 0.0


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "3", None])
def test_check_rod_length(bad):
    with pytest.raises(ParameterError) as exc:
        check_rod_length(bad)
    assert exc.value.name == "ell"
    assert check_rod_length(4.6) == 4.6


@pytest.mark.parametrize("bad", [0.0, -0.5, 1.0000001, 2.0, math.nan, math.inf])
@pytest.mark.parametrize(
    "fn",
    [
        ring_limits,
        capped_cylinder_ell,
        lambda v: bulb_and_tube(v, 3.0),
        lambda v: two_caps_shape(v, "max"),
        lambda v: check_ring_radius(v, 1.0),
        rod_length_max,
        lambda v: rod_feasibility(v, 1.5),
        lambda v: check_rod_length(1.5, v=v),
    ],
)
def test_invalid_volume(bad, fn):
    with pytest.raises(ParameterError) as exc:
        fn(bad)
    assert exc.value.name == "v"


def test_other_invalid_inputs():
    with pytest.raises(ParameterError) as exc:
        capped_cylinder(1.9)
    assert exc.value.name == "ell"
    with pytest.raises(ParameterError) as exc:
        capped_cylinder(math.inf)
    assert exc.value.name == "ell"
    with pytest.raises(ParameterError) as exc:
        two_caps_shape(0.7, "min")  # no two-cap r_min shape below 1/sqrt 2
    assert exc.value.name == "v"
    with pytest.raises(ParameterError) as exc:
        two_caps_shape(0.8, "middle")
    assert exc.value.name == "which"
    with pytest.raises(ParameterError) as exc:
        two_caps_shape(0.8, "max", n=1)
    assert exc.value.name == "n"
    with pytest.raises(ParameterError) as exc:
        bulb_and_tube(0.7, 0.0)
    assert exc.value.name == "ell_prime"


# ----------------------------------------------------------------------------- rod lengths


def bulb_and_tube_profile(v, ell, points=4000):
    """A closed meridian of area 4 pi, reduced volume v and pole distance ell: a sphere of
    radius R with a tube of radius a (a hemispherical end) along the axis, R and a solved
    from the exact area and volume of that surface; (rho, z) from pole to pole."""
    from scipy.optimize import fsolve

    def parts(R, a):
        zj = math.sqrt(R * R - a * a)  # where the tube leaves the sphere
        cyl = ell - R - zj - a  # length of the tube's cylinder
        area = 2 * math.pi * R * (R + zj) + 2 * math.pi * a * cyl + 2 * math.pi * a * a
        vol = 4 * math.pi * R**3 / 3 + math.pi * a * a * cyl + 2 * math.pi * a**3 / 3
        return zj, cyl, area, vol

    def eqs(x):
        _, _, area, vol = parts(*x)
        return [area / FOUR_PI - 1, vol / (FOUR_PI / 3) - v]

    R, a = fsolve(eqs, [v ** (1 / 3), 2 * (1 - v ** (2 / 3)) / ell], xtol=1e-12)
    zj, cyl, _, _ = parts(R, a)
    assert 0 < a < R and cyl > 0
    top = zj + cyl  # the tube's cap is centred here
    t = np.linspace(0, math.pi / 2, points)
    cap = (a * np.sin(t), top + a * np.cos(t))
    tube = (np.full(points, a), np.linspace(top, zj, points))
    alpha = np.linspace(math.asin(a / R), math.pi, points)
    sphere = (R * np.sin(alpha), R * np.cos(alpha))
    rho = np.concatenate([cap[0], tube[0], sphere[0]])
    z = np.concatenate([cap[1], tube[1], sphere[1]])
    return rho, z


@pytest.mark.parametrize(("v", "ell"), [(0.5, 40.0), (0.9, 10.0), (0.99, 5.0), (0.999, 3.0)])
def test_below_v1_a_shape_reaches_any_rod_length(v, ell):
    """For v < 1 the rod has no upper limit: a bulb with a tube of area 4 pi and volume v
    has its poles ell apart (its area and volume measured on its meridian)."""
    rho, z = bulb_and_tube_profile(v, ell)
    area, vol = revolution_area_volume(rho, z)
    assert area / FOUR_PI == pytest.approx(1.0, abs=1e-5)
    assert vol / (FOUR_PI / 3) == pytest.approx(v, abs=1e-5)
    assert z.max() - z.min() == pytest.approx(ell, rel=1e-12)
    assert rod_length_max(v) == math.inf
    assert rod_feasibility(v, ell) == ""
    assert check_rod_length(ell, v=v) == ell


def test_at_v1_the_rod_is_at_most_the_unit_spheres_diameter():
    """At v = 1 the vesicle is the unit sphere (a capped cylinder longer than 2 already has
    v < 1, and so does every shape of area 4 pi but the sphere): its poles are 2 apart, a
    longer rod is refused with the reason, a shorter one is released (feasible)."""
    rho, z = two_caps_shape(1.0, "max", n=20001)  # the unit sphere
    area, vol = revolution_area_volume(rho, z)
    assert area / FOUR_PI == pytest.approx(1.0, abs=1e-8)
    assert vol / (FOUR_PI / 3) == pytest.approx(1.0, abs=1e-8)
    assert z.max() - z.min() == pytest.approx(rod_length_max(1.0), abs=1e-12)
    assert rod_length_max(1.0) == 2.0
    assert all(capped_cylinder(ell)[1] < 1.0 for ell in (2.001, 2.5, 3.0))
    for ell in (0.5, 1.0, 1.999, 2.0):
        assert rod_feasibility(1.0, ell) == ""
        assert check_rod_length(ell, v=1.0) == ell
    for ell in (2.0 + 1e-9, 3.0, 50.0):
        reason = rod_feasibility(1.0, ell)
        assert "unit sphere" in reason and "2 apart" in reason
        with pytest.raises(ParameterError) as exc:
            check_rod_length(ell, v=1.0)
        assert exc.value.name == "ell" and "<= 2" in str(exc.value) and reason in str(exc.value)


def test_relax_rod_refuses_an_impossible_rod_before_solving(monkeypatch):
    from vesicle.filaments.rod import relaxation as rod
    from vesicle.model.dynamics import Problem

    def no_solve(*args, **kwargs):
        raise AssertionError("a solve was started")

    for name in ("_free_state", "_relax_explicit", "symmetric_run"):
        monkeypatch.setattr(rod, name, no_solve)
    for method in ("fast", "explicit"):
        with pytest.raises(ParameterError) as exc:
            rod.relax_rod(Problem(mode="area_volume", v=1.0, rod=3.0), n=16, method=method)
        assert exc.value.name == "ell" and "unit sphere" in exc.value.valid

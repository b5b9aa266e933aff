"""The dissipative dynamics and its two integrators, checked against exact physics."""

import math
from dataclasses import replace

import numpy as np
import pytest

from vesicle.errors import ParameterError
from vesicle.impurities.spectra import shape_spectrum
from vesicle.model.dynamics import Problem
from vesicle.model.gauge import DEFAULT, EQUAL, POINT_LOAD, Gauge
from vesicle.model.shapes import legendre, sphere, spheroid
from vesicle.solvers.integrators import explicit, fast, relax


def _mode_rate(method, l, p, n):
    """Measured decay rate of a P_l deformation at fixed area and pressure p.

    The discrete sphere is an equilibrium only to O(h²); the unperturbed run is subtracted
    so that the linear dynamics about the discrete equilibrium is what is measured.
    """
    beta = -(l + 2) * (l - 1) * (l * (l + 1) - p / 2)  # Eq. 25, c0 = 0
    t_end = 1.2 / abs(beta)
    problem = Problem(mode="area_pressure", pressure=p)

    def run(contour):
        ts, amps = [], []

        def obs(t, rho, z, lam):
            ts.append(t)
            amps.append(shape_spectrum(rho, z, l)[l])

        if method == "fast":
            fast(
                problem,
                contour,
                dt_fixed=0.005 / abs(beta),
                max_time=t_end,
                observer=obs,
                stop_at_tol=False,
            )
        else:
            explicit(
                problem,
                contour,
                dt=0.03 * (math.pi / n) ** 4,
                max_time=t_end,
                observer=obs,
                observe_every=25,
                stop_at_tol=False,
            )
        return np.array(ts), np.array(amps)

    t, a = run(legendre(n, {l: 1e-3}))
    _, a0 = run(sphere(n))
    return np.polyfit(t, np.log(np.abs(a - a0)), 1)[0], beta


@pytest.mark.parametrize("p", [0.0, -20.0])
@pytest.mark.parametrize("l", [2, 3, 4])
def test_mode_decay_rate_fast(l, p):
    rate, beta = _mode_rate("fast", l, p, 32)
    assert rate == pytest.approx(beta, rel=0.02)


@pytest.mark.parametrize(("l", "p"), [(2, -20.0), (3, 0.0), (4, 0.0), (3, -20.0), (4, -20.0)])
def test_mode_decay_rate_explicit(l, p):
    rate, beta = _mode_rate("explicit", l, p, 24)
    assert rate == pytest.approx(beta, rel=0.02)


@pytest.mark.slow
def test_mode_decay_rate_explicit_l2_p0():
    rate, beta = _mode_rate("explicit", 2, 0.0, 24)
    assert rate == pytest.approx(beta, rel=0.02)


def test_sphere_stays_put():
    """The sphere at fixed area and pressure is (to the discretisation) an equilibrium."""
    n = 120
    res = fast(Problem(mode="area_pressure", pressure=-20.0), sphere(n))
    assert res.converged
    geo = res.geometry
    assert abs(res.energy - 1) < 1e-6
    assert np.max(np.abs(geo.h - 2)) < 1e-4
    assert np.max(np.abs(np.hypot(geo.rho, geo.z) - 1)) < 1e-5
    assert res.sigma == pytest.approx(10.0, abs=1e-3)  # sphere: σ = −p R/2


@pytest.mark.parametrize("gauge", [EQUAL, DEFAULT], ids=["equal", "adaptive"])
@pytest.mark.parametrize("kind", ["prolate", "oblate"])
def test_fast_relaxes_spheroid_to_free_shape(kind, gauge):
    n = 60
    problem = Problem(mode="area_volume", v=0.7, gauge=gauge)
    res = fast(problem, spheroid(n, 0.7, kind), record=True)
    assert res.converged
    geo = res.geometry
    assert abs(geo.area / (4 * math.pi) - 1) < 1e-6
    assert abs(geo.reduced_volume / 0.7 - 1) < 1e-6
    e = res.history["energy"]
    assert e[-1] < e[0]
    # the nodes are where the gauge puts them: m c the same on every chord
    mc = geo.chords * gauge.monitor(geo.rho, geo.z)
    assert np.ptp(mc) / np.mean(mc) < 1e-8
    if gauge == EQUAL:
        # the pseudo-transient steps: E falls at every step (the sub-1e-9 rise of the
        # time-accurate approach, see test_energy_rise_is_the_discretisation_offset, falls
        # between the samples of these long steps).  With the adaptive gauge the nodes
        # move along the curve as well, and the discrete E of a state the iteration
        # passes through need not lie above that of the fixed point.
        assert np.all(np.diff(e) <= 1e-13 * e[0])
    if kind == "prolate":
        assert geo.equator_radius == pytest.approx(0.425, abs=0.01)
        assert geo.c2[n // 2] < 0  # a waist: the paper's C2 < 0 at the equator
        assert geo.pole_distance > 3.5
    else:
        assert geo.equator_radius == pytest.approx(1.2285, abs=0.01)
        assert geo.pole_distance < 0.6


def _time_accurate_rise(n):
    """Relative rise of E above its minimum along a time-accurate relaxation of the
    prolate spheroid at v = 0.7 (fixed steps, to t = 4)."""
    problem = Problem(mode="area_volume", v=0.7, gauge=EQUAL)
    first = fast(problem, spheroid(n, 0.7, "prolate"), record=True, dt_fixed=2e-3, max_time=0.2)
    last = fast(problem, first.contour, record=True, dt_fixed=2e-2, max_time=3.8)
    assert last.converged
    e = np.concatenate([first.history["energy"], last.history["energy"]])
    assert e[-1] < e[0]
    return (e[-1] - e.min()) / e[0], np.max(np.diff(e)) / e[0]


def test_energy_rise_is_the_discretisation_offset():
    """The energy never rises beyond the discretisation offset.

    The discrete v_n is the gradient of the discrete energy only up to O(N^-4), so the
    fixed point of the dynamics sits O(N^-4) away from the minimum of the discrete E and,
    on the final approach, E can climb from that minimum to the fixed point by
    O(N^-4)^2 = O(N^-8).  Measured (prolate v = 0.7): 8.8e-9 at N = 48, 3e-11 at 96, 5e-12
    at 120 (relative); the oblate shows none above round-off.
    """
    r48, _ = _time_accurate_rise(48)
    r96, _ = _time_accurate_rise(96)
    r120, step120 = _time_accurate_rise(120)
    assert r48 < 5e-8
    assert math.log2(r48 / r96) > 6.0  # measured 8
    assert r120 < 5e-11
    assert step120 < 1e-11


def test_explicit_relaxes_and_agrees_with_fast():
    """Same start, same equilibrium; A and V kept, energy never rises, nodes equidistant."""
    n = 24
    problem = Problem(mode="area_volume", v=0.8)
    start = spheroid(n, 0.8, "prolate")
    # the same discretisation: Eq. 10 keeps the explicit scheme's nodes at equal chords
    ref = fast(replace(problem, gauge=EQUAL), start)
    res = explicit(problem, start, tol=1e-6, record_every=500)
    assert ref.converged and res.converged
    assert res.energy == pytest.approx(ref.energy, rel=1e-4)
    geo = res.geometry
    assert abs(geo.area / (4 * math.pi) - 1) < 1e-6
    assert abs(geo.reduced_volume / 0.8 - 1) < 1e-6
    e = res.history["energy"]
    assert np.all(np.diff(e) <= 1e-6 * e[0])  # truncation mismatch at N = 24: 3.5e-7
    a = res.history["area"]
    assert np.max(np.abs(a / (4 * math.pi) - 1)) < 1e-6
    assert np.ptp(geo.chords) / np.mean(geo.chords) < 0.01


def test_area_and_volume_do_not_drift_over_a_long_explicit_run():
    n = 24
    problem = Problem(mode="area_volume", v=0.9)
    res = explicit(
        problem, spheroid(n, 0.9, "oblate"), max_steps=20000, stop_at_tol=False, record_every=1000
    )
    a, v = res.history["area"], res.history["volume"]
    assert np.max(np.abs(a / (4 * math.pi) - 1)) < 1e-6
    assert np.max(np.abs(v / (0.9 * 4 * math.pi / 3) - 1)) < 1e-6


def test_energy_converges_in_n():
    """Free prolate at v = 0.7: the energy converges at (at least) second order in N."""
    e = [
        fast(Problem(mode="area_volume", v=0.7), spheroid(n, 0.7, "prolate")).energy
        for n in (30, 60, 120)
    ]
    order = math.log2(abs(e[0] - e[1]) / abs(e[1] - e[2]))
    assert order > 1.8
    assert abs(e[2] - e[1]) < 1e-4 * e[2]


def test_tension_pressure_mode_sphere_radius():
    """Given σ and p the sphere radius is R = −2σ/p (v_n = −2σ/R − p = 0).

    That sphere is unstable to a change of size (d v_n/dR = 2σ/R² > 0), so the dynamics
    runs away from it; Newton's method from the start (dt0 → ∞) finds it.
    """
    problem = Problem(mode="tension_pressure", tension=5.0, pressure=-8.0)
    res = fast(problem, sphere(40), dt0=1e12)
    assert res.converged
    r = np.hypot(res.geometry.rho, res.geometry.z)
    assert np.mean(r) == pytest.approx(1.25, rel=1e-5)


def test_relax_rejects_bad_method_and_tolerance():
    with pytest.raises(ParameterError, match="method"):
        relax(Problem(mode="area_volume", v=0.9), sphere(20), method="rk4")
    with pytest.raises(ParameterError, match="tol"):
        relax(Problem(mode="area_volume", v=0.9), sphere(20), tol=-1.0)


@pytest.mark.parametrize("extra", [{}, {"rod": 3.0}, {"ring": 0.6}])
def test_coloured_jacobian_equals_dense_jacobian(extra):
    """The banded colouring assumes every row reaches ±4 nodes; check it column by column."""
    from vesicle.solvers.integrators import FastSystem

    n = 20
    problem = Problem(mode="area_volume", v=0.8, **extra)
    c = spheroid(n, 0.8, "prolate")
    sysm = FastSystem(problem, n)
    lam = dict.fromkeys(problem.multipliers(), 0.3)
    # the ring's tie is held fixed in the differences, exact where its μ vanishes (at a
    # mirror-symmetric state; vesicle.model.ring_models.RingRows): the colouring is checked there
    lam["ring_slip"] = 0.0
    y = sysm.lay.pack(c.rho, c.z, lam)
    r0, geo, _ = sysm.residual(y, y, 10.0)
    jac = sysm.jacobian(y, y, 10.0, r0[: sysm.lay.n_local], geo).toarray()
    dense = np.empty_like(jac)
    eps = 1e-7
    for k in range(len(y)):
        yp, ym = y.copy(), y.copy()
        yp[k] += eps
        ym[k] -= eps
        dense[:, k] = (sysm.residual(yp, y, 10.0)[0] - sysm.residual(ym, y, 10.0)[0]) / (2 * eps)
    assert np.max(np.abs(jac - dense)) < 1e-5 * np.max(np.abs(dense))


def test_chord_steps_save_jacobians_and_keep_the_solution(monkeypatch):
    """A warm start that Newton's method finishes in a few steps takes some of them with
    the last LU factors (fewer Jacobians than steps) and ends on the state that full
    Newton steps give."""
    import vesicle.solvers.integrators as solvers

    problem = Problem(mode="area_volume", v=0.7)
    base = fast(problem, spheroid(60, 0.7, "prolate"))
    nxt = Problem(mode="area_volume", v=0.71)
    calls = []
    jacobian = solvers.FastSystem.jacobian

    def counted(self, *args, **kwargs):
        calls.append(1)
        return jacobian(self, *args, **kwargs)

    monkeypatch.setattr(solvers.FastSystem, "jacobian", counted)

    def solve():
        calls.clear()
        res = fast(nxt, base.contour, multipliers=base.multipliers, dt0=1e12)
        assert res.converged
        return res, len(calls)

    chord, n_chord = solve()
    monkeypatch.setattr(solvers, "CHORD_RATIO", 0.0)
    full, n_full = solve()
    assert n_full == full.steps  # one Jacobian per step without chord steps
    assert n_chord < chord.steps
    assert n_chord < n_full
    assert abs(chord.energy - full.energy) < 1e-10
    assert np.max(np.abs(chord.contour.z - full.contour.z)) < 1e-7


def test_point_load_grading_is_fixed_from_its_n_on_and_grows_below():
    """The axis grading b of the rod's gauge is the same at every N ≥ 120 (so the graded
    region is refined with N) and grows as 1/N below (coarse grids still grade)."""
    b = POINT_LOAD.axis
    assert POINT_LOAD.grading(120) == POINT_LOAD.grading(240) == POINT_LOAD.grading(960) == b
    assert POINT_LOAD.grading(60) == pytest.approx(2.0 * b)
    assert POINT_LOAD.grading(24) == pytest.approx(10.0 * math.pi / 24)
    assert Gauge(axis=b, axis_n=0).grading(24) == b
    assert "120/N" in POINT_LOAD.label() and "(pi/N)^1.5" in POINT_LOAD.label()


@pytest.mark.parametrize("n", [120, 360])
def test_gauge_row_roundoff_bounds_the_rows_change_under_last_place_moves(n):
    """Gauge.roundoff, the level the continuation holds the gauge rows to on very short
    chords, is above the change of the rows when every node moves by 4 units in the last
    place (a prolate placed by the point-load gauge, pole chord 1.2e-3 at N = 120 and
    8.5e-5 at N = 360, where the rows move by 4.3e-10 and 1.1e-7), and not far above it:
    within a factor 10 (measured 1.9 and 1.6)."""
    t = np.linspace(0.0, np.pi, n + 1)
    rho, z = POINT_LOAD.place(0.8 * np.sin(t), -1.4 * np.cos(t))
    w = POINT_LOAD.smoothed(rho, z)
    rows = POINT_LOAD.rows(rho, z, w)
    size = max(float(np.max(np.abs(rho))), float(np.max(np.abs(z))))
    rng = np.random.default_rng(1)
    step = 4.0 * np.finfo(float).eps * size
    change = 0.0
    for _ in range(8):
        rp = rho + step * rng.uniform(-1.0, 1.0, n + 1)
        rp[0] = rp[-1] = 0.0
        zp = z + step * rng.uniform(-1.0, 1.0, n + 1)
        change = max(change, float(np.max(np.abs(POINT_LOAD.rows(rp, zp, w) - rows))))
    level = POINT_LOAD.roundoff(float(np.min(np.hypot(np.diff(rho), np.diff(z)))), size)
    assert change <= level <= 10.0 * change
    assert EQUAL.roundoff(1e-4, size) == 0.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"floor": 0.5}, "gauge floor"),
        ({"axis_n": -1}, "gauge axis_n"),
        ({"axis": 11}, "gauge axis"),
    ],
)
def test_bad_gauge_parameters_raise(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        Gauge(**kwargs)

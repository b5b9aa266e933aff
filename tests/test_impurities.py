"""Curvature-coupled impurities (Sec. 5): the simulation against the linear theory of
Eqs. 25-26, conservation (Eq. 20), the energy budget, the two integrators, the API."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.special import eval_legendre

from vesicle.errors import ParameterError
from vesicle.impurities import (
    ImpurityParams,
    arclength_spectrum,
    domain_count,
    energy_rate,
    free_energy,
    legendre_field,
    linear_mode_rate,
    noise_amplitudes,
    run_from_noise,
    simulate,
)
from vesicle.impurities.spectra import field_spectrum, shape_spectrum
from vesicle.model.gauge import EQUAL
from vesicle.model.geometry import Geometry
from vesicle.model.shapes import legendre, sphere

N = 32


def unit_sphere(n: int):
    """The discrete sphere rescaled to area 4π exactly (the target of the constraint)."""
    from vesicle.model.geometry import Contour

    c = sphere(n)
    k = math.sqrt(4 * math.pi / c.geometry().area)
    return Contour(c.rho * k, c.z * k)


# ----------------------------------------------------------------------------- parameters


def test_params_are_validated():
    ok = {"b": 0.1, "a2": 1.0, "a4": 1.0, "lam": 3.0, "d": 1.0}
    ImpurityParams(**ok)
    bad = [
        ("b", 0.0),
        ("b", -0.1),
        ("d", 0.0),
        ("d", -1.0),
        ("a4", -0.5),
        ("a2", math.nan),
        ("lam", math.inf),
        ("b", "0.1"),
        ("d", True),
        ("c0", math.nan),
        ("p", -math.inf),
    ]
    for name, value in bad:
        with pytest.raises(ParameterError) as exc:
            ImpurityParams(**{**ok, name: value})
        assert exc.value.name == name
        assert name in str(exc.value)
    p = ImpurityParams(**ok)
    with pytest.raises(AttributeError):
        p.b = 1.0  # frozen


def test_run_arguments_are_validated():
    prm = ImpurityParams(0.1, 1.0, 1.0, 3.0, 1.0)
    for kw in ({"n": 33}, {"n": 8}, {"t_end": 0.0}, {"t_end": -1.0}, {"n_frames": 1}):
        with pytest.raises(ParameterError):
            run_from_noise(prm, **{"n": N, "t_end": 1e-3, "n_frames": 3, **kw})
    with pytest.raises(ParameterError):
        run_from_noise(prm, n=N, t_end=1e-3, n_frames=3, method="rk4")


# ----------------------------------------------------------------------------- diagnostics


def test_domain_count_of_legendre_modes():
    c = sphere(120)
    x = np.cos(np.arctan2(c.rho, c.z))
    rng = np.random.default_rng(1)
    for l in range(1, 11):
        phi = eval_legendre(l, x)
        assert domain_count(phi) == l
        # noise below the threshold is ignored
        assert domain_count(phi + 1e-3 * rng.uniform(-1, 1, len(phi))) == l
    assert domain_count(np.zeros(5)) == 0


def test_arclength_spectrum_is_the_legendre_spectrum_on_the_sphere():
    c = unit_sphere(64)
    phi = legendre_field(c, {2: 0.3, 5: -0.2, 9: 0.1})
    a = arclength_spectrum(phi, 12)
    b = field_spectrum(c.rho, c.z, phi, 12)
    np.testing.assert_allclose(a, b, atol=1e-6)
    np.testing.assert_allclose(a[[2, 5, 9]], [0.3, -0.2, 0.1], atol=1e-6)


def test_noise_is_seeded_and_bounded():
    a = noise_amplitudes(7, 32, 1e-3)
    assert a.shape == (33,) and a[0] == 0.0
    assert np.all(np.abs(a) <= 1e-3) and np.count_nonzero(a[1:]) == 32
    np.testing.assert_array_equal(a, noise_amplitudes(7, 32, 1e-3))
    assert not np.array_equal(a, noise_amplitudes(8, 32, 1e-3))
    c = unit_sphere(N)
    phi = legendre_field(c, a)
    assert abs(c.geometry().integrate(phi)) < 1e-18


# ----------------------------------------------------------------------------- Eq. 26


def measured_rate(params: ImpurityParams, l: int, n: int = N, amp: float = 1e-4):
    """(β+ of Eq. 26, the rate measured in the simulation) by
    :func:`vesicle.impurities.linear_mode_rate`: start on the eigenvector of Eq. 26, fixed
    Δt = 0.005/|β+|, subtract an unperturbed run, project on the left eigenvector, fit."""
    res = linear_mode_rate(params, l, n, amplitude=amp)
    return res["beta_plus"], res["measured"]


RATE_CASES = [
    # (b, a2, a4, lam, d, c0, p), l[, N]
    ((0.1, 1.0, 1.0, 3.0, 1.0, 0.0, 0.0), 2),  # Fig. 6 parameters, coupled, growing
    ((0.1, 1.0, 1.0, 3.0, 1.0, 0.0, 0.0), 6),  # its l* = 6
    ((0.1, -1.0, 1.0, 3.0, 1.0, 0.0, 0.0), 3),  # Fig. 5 parameters, a2 < 0
    ((0.1, -1.0, 1.0, 3.0, 1.0, 0.0, 0.0), 7),  # its l* = 7 of Eq. 25
    ((0.1, -1.0, 1.0, 3.0, 1.0, 0.0, 0.0), 11, 64),  # past the band: decaying, coupled
    ((0.1, -2.0, 1.0, 0.0, 1.0, 0.0, 0.0), 2),  # λ = 0, spontaneous separation (Fig. 4b)
    ((0.1, -2.0, 1.0, 0.0, 1.0, 0.0, 0.0), 5),  # λ = 0, decaying impurity wave
    ((0.1, 1.0, 1.0, 0.0, 1.0, 0.0, 0.0), 3),  # λ = 0, a2 > 0: M_φφ
    ((0.1, 5.0, 1.0, 0.5, 1.0, 0.0, 0.0), 2),  # β+ is the shape mode
    ((0.1, 1.0, 1.0, 3.0, 1.0, 0.0, -40.0), 4),  # Fig. 9: fixed pressure p = −40
]


@pytest.mark.parametrize(
    "case", RATE_CASES, ids=lambda c: f"a2={c[0][1]}-lam={c[0][3]}-p={c[0][6]}-l={c[1]}"
)
def test_single_mode_grows_at_eq26_rate(case):
    prm, l, *n = case
    params = ImpurityParams(*prm)
    beta, slope = measured_rate(params, l, n[0] if n else N)
    # the implicit Euler step alone biases the rate by β Δt / 2 = 0.25 %
    assert slope == pytest.approx(beta, rel=0.03), (beta, slope)


def test_frozen_jacobian_keeps_the_measured_rate(monkeypatch):
    """The fixed-step runs of linear_mode_rate solve with their first step's LU: one
    Jacobian per run instead of one per step, the same rate to 1e-5 of max(|β+|, 1)."""
    import vesicle.impurities.implicit_system as imp

    calls = []
    stiffness = imp._ImplicitSystem.stiffness

    def counted(self, *args):
        calls.append(1)
        return stiffness(self, *args)

    monkeypatch.setattr(imp._ImplicitSystem, "stiffness", counted)
    params = ImpurityParams(0.1, -2.0, 1.0, 2.0, 1.0)  # Fig. 4b, λ = 2: a growing mode
    fresh = linear_mode_rate(params, 2, 32, steps=60, frozen=False)
    n_fresh = len(calls)
    calls.clear()
    frozen = linear_mode_rate(params, 2, 32, steps=60)
    assert n_fresh == 2 * 60 and len(calls) == 2
    scale = max(abs(fresh["beta_plus"]), 1.0)
    assert abs(frozen["measured"] - fresh["measured"]) < 1e-5 * scale
    assert frozen["measured"] == pytest.approx(frozen["beta_plus"], rel=0.01)


# ----------------------------------------------------------------------------- conservation


def test_noise_run_conserves_phi_and_area_and_is_self_describing():
    params = ImpurityParams(0.1, -1.0, 1.0, 3.0, 1.0)  # Fig. 5: grows to |φ| ~ 1 by t = 0.06
    run = run_from_noise(params, n=N, t_end=0.06, seed=3, n_frames=25)
    assert run.status == "completed"
    dg = run.diagnostics
    assert dg["phi_max"][-1] > 0.5  # the nonlinear stage was reached
    assert np.max(np.abs(dg["phi_integral"])) < 1e-14 * 4 * math.pi * np.max(dg["phi_max"])
    assert np.max(np.abs(dg["area"] / (4 * math.pi) - 1.0)) < 1e-12
    s = run.summary()
    json.dumps(s)
    for key in (
        "l_star_linear",
        "early_dominant_mode",
        "late_dominant_mode",
        "early_domain_count",
        "late_domain_count",
        "max_abs_phi_integral",
        "max_rel_area_error",
        "t_end",
        "wall_time",
    ):
        assert key in s
    assert s["l_star_linear"] == 7 and s["seed"] == 3 and s["t_end"] == pytest.approx(0.06)
    ds = run.to_dataset()
    assert ds.sizes["time"] == 25 and ds.sizes["s"] == N + 1
    for name in ("rho", "z", "phi"):
        assert ds[name].dims == ("time", "s")
    for name in ("shape_spectrum", "phi_spectrum"):
        assert ds[name].dims == ("time", "l")
    for name in ("dominant_mode", "domain_count", "area", "phi_integral", "energy", "free_energy"):
        assert ds[name].dims == ("time",)
    # energy is the bending part of F (Eq. 1), free_energy the whole of Eqs. 1 and 16-18
    last = Geometry(ds["rho"].values[-1], ds["z"].values[-1])
    parts = free_energy(last, ds["phi"].values[-1], run.params)
    assert float(ds["energy"][-1]) == pytest.approx(last.energy(run.params.c0), rel=1e-12)
    assert float(ds["free_energy"][-1]) == pytest.approx(parts["total"], rel=1e-12)
    assert float(ds["free_energy"][-1] - ds["energy"][-1]) == pytest.approx(
        parts["gradient"] + parts["bulk"] + parts["coupling"] + parts["pressure"], abs=1e-12
    )
    # s/L of the nodes: 0 and 1 at the poles, increasing; j/N where the nodes are equidistant
    frac = ds["arclength_fraction"].values
    assert np.all(frac[:, 0] == 0) and np.allclose(frac[:, -1], 1) and np.all(np.diff(frac) > 0)
    assert np.array_equal(ds["s"].values, np.arange(N + 1))
    for name in list(ds.data_vars) + list(ds.coords):
        assert ds[name].attrs.get("units") and ds[name].attrs.get("long_name"), name
    assert ds.attrs["seed"] == 3 and ds.attrs["N"] == N
    assert json.loads(ds.attrs["params"])["lam"] == 3.0


def test_energy_budget_includes_the_dilution_term():
    """dF/dt measured along a run equals −∫u_n v_n − ∫μφHv_n − d∫(∂_sμ)² (energy_rate)."""
    params = ImpurityParams(0.1, 1.0, 1.0, 3.0, 1.0)
    c = legendre(N, {3: 0.05, 4: 0.03})
    phi = legendre_field(c, {2: 0.2, 3: 0.4, 5: 0.3})
    tau = 2e-5
    run = simulate(params, c, phi, [0.0, tau, 2 * tau], rtol=1e-6)
    f = [
        free_energy(Geometry(r, z), p, params)["total"] for r, z, p in zip(run.rho, run.z, run.phi)
    ]
    measured = (f[2] - f[0]) / (2 * tau)
    budget = energy_rate(Geometry(run.rho[1], run.z[1]), run.phi[1], params)
    assert measured == pytest.approx(budget["total"], rel=1e-2)
    # without the φHv_n term of Eq. 22 the budget would be off by more than 5 %
    assert abs(measured - (budget["total"] - budget["dilution"])) > 0.05 * abs(measured)


# ----------------------------------------------------------------------------- methods


def test_explicit_and_implicit_agree_on_a_short_run():
    params = ImpurityParams(0.1, -1.0, 1.0, 3.0, 1.0)
    c = unit_sphere(N)
    phi = legendre_field(c, {2: 0.05, 4: 0.1, 7: -0.05})
    times = [0.0, 1e-3, 2e-3]
    ex = simulate(params, c, phi, times, method="explicit")
    # the same discretisation: the explicit scheme keeps its nodes at equal chords
    im = simulate(params, c, phi, times, rtol=1e-4, gauge=EQUAL)
    f0 = field_spectrum(c.rho, c.z, phi, 12)
    fe = field_spectrum(ex.rho[-1], ex.z[-1], ex.phi[-1], 12)
    fi = field_spectrum(im.rho[-1], im.z[-1], im.phi[-1], 12)
    assert np.max(np.abs(fe - fi)) < 0.01 * np.max(np.abs(fe - f0))
    se = shape_spectrum(ex.rho[-1], ex.z[-1], 12)
    si = shape_spectrum(im.rho[-1], im.z[-1], 12)
    assert np.max(np.abs(se - si)) < 0.01 * np.max(np.abs(se))
    assert abs(ex.diagnostics["phi_integral"][-1]) < 1e-15


# ----------------------------------------------------------------------------- linear algebra


def test_bordered_lu_solves_a_bordered_banded_system():
    """The banded LU with its Schur border (vesicle.numerics.banded) against a dense solve, for a
    random matrix whose leading block is banded only after its rows and columns are sorted."""
    from vesicle.numerics.banded import BandPattern, BorderedLU

    rng = np.random.default_rng(5)
    n, m, k = 60, 2, 3
    node = np.arange(n) // 2  # two unknowns per node, rows and columns shuffled
    perm_r, perm_c = rng.permutation(n), rng.permutation(n)
    rows, cols = np.nonzero(np.abs(node[:, None] - node[None, :]) <= k)
    rows, cols = perm_r[rows], perm_c[cols]
    a = np.zeros((n + m, n + m))
    a[rows, cols] = rng.standard_normal(len(rows))
    a[perm_r, perm_c] += 8.0  # a regular leading block
    a[:n, n:] = rng.standard_normal((n, m))
    a[n:, :n] = rng.standard_normal((m, n))
    key_r = np.empty(n)
    key_r[perm_r] = node
    key_c = np.empty(n)
    key_c[perm_c] = node
    pattern = BandPattern(key_r, key_c, rows, cols)
    assert pattern.kl <= 2 * k + 1 and pattern.ku <= 2 * k + 1
    ab = pattern.zeros()
    ab.flat[pattern.index(rows, cols)] = a[rows, cols]
    np.testing.assert_array_equal(pattern.dense(ab), a[:n, :n])
    lu = BorderedLU(pattern, ab, a[:n, n:], a[n:, :n])
    rhs = rng.standard_normal(n + m)
    np.testing.assert_allclose(lu.solve(rhs), np.linalg.solve(a, rhs), rtol=1e-10, atol=1e-12)
    with pytest.raises(ValueError):
        pattern.index([perm_r[0]], [perm_c[-1]])  # outside the band
    singular = pattern.zeros()
    with pytest.raises(RuntimeError):
        BorderedLU(pattern, singular, a[:n, n:], a[n:, :n])


def _implicit_state(n: int = 16):
    """An adaptive-gauge state with shape and φ well away from the sphere (Fig. 5
    parameters), its system and packed unknowns."""
    import vesicle.impurities.implicit_system as imp
    from vesicle.model.gauge import DEFAULT

    params = ImpurityParams(0.1, -1.0, 1.0, 3.0, 1.0)
    c = legendre(n, {2: 0.1, 3: 0.05})
    phi = legendre_field(c, {2: 0.3, 3: 0.2, 4: -0.2})
    rho, z, phi = DEFAULT.place(c.rho, c.z, fields=(phi,))
    sysm = imp._ImplicitSystem(params, n)
    return sysm, sysm.lay.pack(rho, z, phi, 0.3, 0.01)


def test_step_matrix_is_the_jacobian_of_the_residual():
    """M/Δt + K as assembled in band storage with its border (coloured forward differences,
    three colours for the gauge's W, analytic multiplier columns and constraint rows)
    equals the dense central-difference Jacobian of the residual, column by column, plus
    the mass part; and the bordered solve solves it."""
    sysm, y = _implicit_state()
    lin = sysm.linearisation(y)
    dt = 1e-3
    a = sysm.matrix(lin, dt).toarray()
    k = a - sysm.matrix(lin, 1e300).toarray()  # the mass part M/Δt alone
    dense = np.empty_like(a)
    eps = 1e-7
    for j in range(len(y)):
        yp, ym = y.copy(), y.copy()
        yp[j] += eps
        ym[j] -= eps
        dense[:, j] = (sysm.residual(yp)[0] - sysm.residual(ym)[0]) / (2 * eps)
    scale = np.max(np.abs(dense), axis=1, keepdims=True)
    assert np.max(np.abs(a - k - dense) / scale) < 1e-4
    # the mass part has the rows of the normal and φ equations only
    lay = sysm.lay
    assert not np.any(k[lay.row_gauge : lay.row_phi]) and not np.any(k[lay.n_local :])
    x = sysm.solve(lin, dt)
    assert np.max(np.abs(a @ x + lin.res)) < 1e-12 * np.max(np.abs(lin.res)) * np.max(np.abs(a))


def test_extrapolated_step_is_second_order_for_any_stiffness():
    """The adaptive step 2y₂ − y₁ is a W-method: second order whether its stiffness K is
    the Jacobian at the step's start or that of another state (here with φ 30 % larger),
    while the two half steps y₂ alone are first order.  Global errors over a fixed time
    with 1, 2, 4 steps against 128 steps (N = 16, Δt small enough for the asymptotic
    regime of the stiffest mode)."""
    sysm, y0 = _implicit_state()
    for _ in range(3):  # multipliers and gauge consistent with the state: off the initial layer
        y0 = sysm.extrapolated_step(sysm.linearisation(y0), 1e-5)[0]
    lay = sysm.lay
    other = y0.copy()
    other[lay.off_phi : lay.off_w] *= 1.3
    k_other = sysm.linearisation(other).stiff
    span = 1e-6

    def run(m, stiff=None, part=0):
        y = y0
        for _ in range(m):
            lin = sysm.linearisation(y)
            if stiff is not None:
                lin.stiff = stiff
            y = sysm.extrapolated_step(lin, span / m)[part]
        return y

    ref = run(128)

    def err(y):
        return np.max(np.abs((y - ref)[: lay.off_w]))

    for stiff in (None, k_other):
        e = [err(run(m, stiff)) for m in (1, 2, 4)]
        assert 3.6 < e[0] / e[1] < 4.4 and 3.6 < e[1] / e[2] < 4.4, e
    e = [err(run(m, None, 2)) for m in (1, 2, 4)]
    assert 1.6 < e[0] / e[1] < 2.4 and 1.6 < e[1] / e[2] < 2.4, e


def test_reused_stiffness_keeps_the_run():
    """Adaptive steps that reuse the stiffness of an earlier point (while no unknown has
    moved by more than ``reuse``) give the run of a new stiffness at every solve: the
    same domain counts and dominant modes in every frame, φ within rtol = 1e-3 of its
    amplitude in every frame, with less than half the Jacobians."""
    params = ImpurityParams(0.1, -1.0, 1.0, 3.0, 1.0)
    runs = [
        run_from_noise(params, n=N, t_end=0.06, seed=3, n_frames=25, reuse=r) for r in (0.0, 1e-2)
    ]
    fresh, reused = runs
    assert fresh.stats["jacobians"] >= 2 * fresh.stats["steps"]
    assert reused.stats["jacobians"] < fresh.stats["jacobians"] / 2
    for key in ("domain_count", "dominant_mode"):
        np.testing.assert_array_equal(fresh.diagnostics[key], reused.diagnostics[key])
    amp = np.max(np.abs(fresh.phi), axis=1)
    assert np.max(np.abs(fresh.phi - reused.phi).max(axis=1) / amp) < 1e-3

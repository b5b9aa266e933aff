"""vesicle.numerics.two_parameter on problems with exact answers: a fold curve (the cusp), a
symmetry-breaking branch-point curve (a block of the Jacobian), the zero of a scalar and a
crossing of two scalars, each traced in the second parameter by the engine."""

import math

import numpy as np
import pytest
import scipy.sparse as sp

from vesicle.numerics.continuation import Settings, max_abs
from vesicle.numerics.two_parameter import (
    Condition,
    Conditioned,
    Crossing,
    Family,
    JacobianBlock,
    MinimallyAugmented,
    pitchfork_coefficient,
    trace,
    trace_both,
)


# ----------------------------------------------------------------------------------------
# problems
# ----------------------------------------------------------------------------------------
def tight(f):
    """The residual norm of the families: max |F| against 1e-13 (``Settings.tol`` = 1)."""
    return max_abs(f) / 1e-13


def cusp_residual(x, lam, mu):
    """u³ − μu + λ = 0 with two slaved unknowns, v = u², w = sin u + v²."""
    u, v, w = x
    return np.array([u**3 - mu * u + lam, v - u**2, w - math.sin(u) - v**2])


def cusp_jac(x, mu):
    u, v, _ = x
    return sp.csc_matrix(
        [[3 * u**2 - mu, 0.0, 0.0], [-2 * u, 1.0, 0.0], [-math.cos(u), -2 * v, 1.0]]
    )


def cusp_family():
    """F_x is triangular with det 3u² − μ: folds at u = ±√(μ/3), the upper one at
    λ = 2 (μ/3)^(3/2)."""

    def jacobian(x, lam, mu):
        return cusp_jac(x, mu), np.array([1.0, 0, 0]), np.array([-x[0], 0, 0])

    return Family(cusp_residual, jacobian, tight)


def fold_lam(mu):
    return 2.0 * (mu / 3.0) ** 1.5


def cusp_start(mu):
    u = math.sqrt(mu / 3.0) + 0.02  # off the fold: the corrector finds it
    x = np.array([u, u**2, math.sin(u) + u**4])
    return np.append(x, fold_lam(mu) + 0.01)


def settings(**kw):
    base = {
        "ds": 0.05,
        "ds_max": 0.1,
        "ds_min": 1e-8,
        "tol": 1.0,
        "newton": "chord",
        "max_steps": 200,
    }
    base.update(target_newton=6, max_newton=12)
    base.update(kw)
    return Settings(**base)


# ----------------------------------------------------------------------------------------
# fold curves
# ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("central", [False, True])
def test_fold_curve_of_the_cusp_is_exact(central):
    """The traced fold curve is λ = 2 (μ/3)^(3/2) at every point and at the targets, the
    parameter derivatives by mixed differences of the residual (no exact J_μ given), g's
    gradient by forward or central directional differences of J."""
    fam = cusp_family()
    block = JacobianBlock(
        jacobian=lambda y, lam, mu: cusp_jac(y, mu), residual=cusp_residual, central=central
    )
    ext = MinimallyAugmented(fam, block, g_tol=1e-12)
    targets = (1.25, 1.75)
    lo, hi = trace_both(
        ext,
        cusp_start(1.5),
        1.5,
        settings(lam_min=1.0, lam_max=2.0, targets=targets),
        refresh_every=3,
    )
    for b in (lo, hi):
        assert b.status == "bound"
        lam = b.x[:, -1]
        assert np.max(np.abs(lam - fold_lam(b.lam))) < 1e-10
        assert np.max(np.abs(b.x[:, 0] - np.sqrt(b.lam / 3.0))) < 1e-9
    found = {round(q.lam, 12): q for b in (lo, hi) for q in b.special if q.kind == "target"}
    assert set(found) == set(targets)
    for mu, q in found.items():
        assert abs(q.x[-1] - fold_lam(mu)) < 1e-11
    ends = sorted([lo.lam[-1], hi.lam[-1]])
    assert ends == pytest.approx([1.0, 2.0], abs=1e-12)


def test_g_vanishes_on_the_traced_fold_and_not_beside_it():
    """g of fresh random borders vanishes on the traced curve (to the corrector's
    tolerance, 1e-12 of its gradient) and is of order 0.1 a step off it along the branch."""
    fam = cusp_family()
    block = JacobianBlock(jacobian=lambda y, lam, mu: cusp_jac(y, mu), residual=cusp_residual)
    ext = MinimallyAugmented(fam, block, g_tol=1e-12)
    b = trace(ext, cusp_start(1.2), 1.2, settings(lam_max=1.6, direction=1))
    rng = np.random.default_rng(3)
    probe = MinimallyAugmented(fam, block, (rng.standard_normal(3), rng.standard_normal(3)))
    on = [abs(probe.value(z, mu)) for z, mu in zip(b.x, b.lam)]
    off = []
    for z, mu in zip(b.x, b.lam):
        u = z[0] + 0.05  # the same family, away from the fold
        off.append(abs(probe.value(np.array([u, u**2, 0.0, 0.0]), mu)))
    assert max(on) < 1e-10
    assert min(off) > 1e-3


def test_refreshed_borders_give_the_same_curve():
    """Border updates between steps change g but not its zero set: one piece and pieces of
    one step agree to 1e-12."""
    fam = cusp_family()
    block = JacobianBlock(jacobian=lambda y, lam, mu: cusp_jac(y, mu), residual=cusp_residual)
    out = []
    for every in (0, 1):
        ext = MinimallyAugmented(fam, block)
        b = trace(
            ext,
            cusp_start(1.0),
            1.0,
            settings(lam_max=1.5, targets=(1.3,)),
            refresh_every=every,
        )
        out.append(next(q.x[-1] for q in b.special if q.kind == "target"))
    assert out[0] == pytest.approx(out[1], abs=1e-12)
    assert out[0] == pytest.approx(fold_lam(1.3), abs=1e-11)


# ----------------------------------------------------------------------------------------
# a symmetry-breaking branch point: a block of the whole Jacobian
# ----------------------------------------------------------------------------------------
def whole_residual(y, lam, mu):
    """R = [a − λ − b², b (a² − μ) − b³]: mirror b → −b; on the symmetric states b = 0,
    a = λ, and the antisymmetric block ∂R₂/∂b = a² − μ vanishes at λ = √μ."""
    a, b = y
    return np.array([a - lam - b**2, b * (a**2 - mu) - b**3])


def whole_jac(y, mu):
    a, b = y
    return sp.csc_matrix([[1.0, -2 * b], [2 * a * b, a**2 - mu - 3 * b**2]])


@pytest.mark.parametrize("scale", ["gradient", "branch"])
def test_branch_point_curve_from_the_antisymmetric_block(scale):
    """On the symmetric sector (x = a) the block Lᵀ J(P x) R with L = R = e_b is singular
    at λ = √μ; the traced curve is that, and g's gradient comes from the directional
    difference of J along the antisymmetric direction (off the sector)."""
    p = sp.csc_matrix(np.array([[1.0], [0.0]]))
    q = sp.csc_matrix(np.array([[0.0], [1.0]]))

    def jacobian(x, lam, mu):
        return sp.csc_matrix([[1.0]]), np.array([-1.0]), np.zeros(1)

    fam = Family(lambda x, lam, mu: np.array([x[0] - lam]), jacobian, tight)
    block = JacobianBlock(
        jacobian=lambda y, lam, mu: whole_jac(y, mu),
        lift=p,
        left=q,
        right=q,
        parameter_derivative=lambda y, lam, mu, u: (np.zeros(2), np.array([0.0, -u[1]])),
    )
    ext = MinimallyAugmented(fam, block, g_tol=1e-12, scale=scale)
    lo, hi = trace_both(
        ext, np.array([1.3, 1.25]), 1.5, settings(lam_min=0.5, lam_max=2.5, targets=(2.0,))
    )
    for b in (lo, hi):
        assert np.max(np.abs(b.x[:, -1] - np.sqrt(b.lam))) < 1e-10
    (q2,) = [q for q in hi.special if q.kind == "target"]
    assert q2.x[-1] == pytest.approx(math.sqrt(2.0), abs=1e-12)


# ----------------------------------------------------------------------------------------
# conditions and crossings
# ----------------------------------------------------------------------------------------
def test_zero_of_a_scalar_traced():
    """F = [x₁ − λ², x₂ − μ x₁], h = x₂ − 1: the zero lies at λ = μ^(−1/2) (exact
    gradient of h; F_μ exact)."""

    def residual(x, lam, mu):
        return np.array([x[0] - lam**2, x[1] - mu * x[0]])

    def jacobian(x, lam, mu):
        return (
            sp.csc_matrix([[1.0, 0.0], [-mu, 1.0]]),
            np.array([-2 * lam, 0.0]),
            np.array([0.0, -x[0]]),
        )

    cond = Condition(lambda x, lam, mu: x[1] - 1.0, lambda x, lam, mu: ([0.0, 1.0], 0.0, 0.0))
    ext = Conditioned(Family(residual, jacobian, tight), cond)
    b = trace(ext, np.array([1.0, 1.0, 1.1]), 1.0, settings(lam_max=3.0, targets=(2.0,)))
    assert b.status == "bound"
    assert np.max(np.abs(b.x[:, -1] - b.lam**-0.5)) < 1e-11
    (t,) = [q for q in b.special if q.kind == "target"]
    assert t.x[-1] == pytest.approx(2**-0.5, abs=1e-12)


def test_a_start_off_every_solution_gives_an_empty_branch():
    """F = x² + 1 + λ² has no real zero: the corrector fails at the start, and trace returns
    the engine's empty branch (status start_failed, its message), pieces or not."""

    def residual(x, lam, mu):
        return np.array([x[0] ** 2 + 1.0 + lam**2])

    def jacobian(x, lam, mu):
        return sp.csc_matrix([[2.0 * x[0]]]), np.array([2.0 * lam]), np.array([0.0])

    cond = Condition(lambda x, lam, mu: x[0], lambda x, lam, mu: ([1.0], 0.0, 0.0))
    ext = Conditioned(Family(residual, jacobian, tight), cond)
    for pieces in (0, 4):
        b = trace(ext, np.array([0.5, 0.5]), 1.0, settings(), refresh_every=pieces)
        assert b.lam.size == 0 and b.status == "start_failed", (pieces, b.status)
        assert b.message


def test_crossing_of_two_families():
    """x_a³ + x_a = λ + μ and x_b = 2λ − μ², scalars s_a = x_a³ + x_a and s_b = x_b:
    equal where λ = μ + μ² (scalar gradients by central differences)."""

    def fa(x, lam, mu):
        return np.array([x[0] ** 3 + x[0] - lam - mu])

    def ja(x, lam, mu):
        return sp.csc_matrix([[3 * x[0] ** 2 + 1]]), np.array([-1.0]), np.array([-1.0])

    def fb(x, lam, mu):
        return np.array([x[0] - 2 * lam + mu**2])

    def jb(x, lam, mu):
        return sp.csc_matrix([[1.0]]), np.array([-2.0]), np.array([2 * mu])

    ext = Crossing(
        Family(fa, ja, tight),
        Family(fb, jb, tight),
        Condition(lambda x, lam, mu: x[0] ** 3 + x[0]),
        Condition(lambda x, lam, mu: x[0]),
        1,
        tol=1e-11,
    )
    lo, hi = trace_both(
        ext, np.array([1.0, 1.5, 0.8]), 0.5, settings(lam_min=0.0, lam_max=1.5, targets=(1.0,))
    )
    for b in (lo, hi):
        lam = b.x[:, -1]
        assert np.max(np.abs(lam - (b.lam + b.lam**2))) < 1e-9
    (t,) = [q for q in hi.special if q.kind == "target"]
    assert t.x[-1] == pytest.approx(2.0, abs=1e-10)


@pytest.mark.parametrize("mu", [1.0, 0.04])
def test_pitchfork_coefficient_of_the_analytic_pitchfork(mu):
    """On R = [a − λ − b², b(a² − μ) − b³] the branch from λ* = √μ is
    λ − λ* = b² (1 − 2λ*)/(2λ*) + O(b⁴): c = −1/2 at μ = 1 (toward smaller λ), 3/2 at
    μ = 0.04 (toward larger λ)."""
    lam = math.sqrt(mu)
    c = pitchfork_coefficient(
        lambda y: whole_residual(y, lam, mu),
        np.array([lam, 0.0]),
        np.array([0.0, 1.0]),
        np.array([0.0, 1.0]),
        np.array([1.0, 0.0]),
        lambda r: np.array([r[0], 0.0]),
    )
    assert c == pytest.approx((1 - 2 * lam) / (2 * lam), rel=1e-5)

"""vesicle.numerics.continuation on problems with exact answers: folds, pitchforks, test-function
zeros, step control and the two modes of the engine."""

import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.special import lambertw

from vesicle.numerics.continuation import (
    Settings,
    System,
    continue_branch,
    null_vector,
    switch_branch,
)


# ----------------------------------------------------------------------------------------
# problems
# ----------------------------------------------------------------------------------------
def scalar_fold():
    """x² + λ − 1 = 0: a fold at λ = 1, x = 0."""
    return System(
        lambda x, lam: x**2 + lam - 1.0,
        lambda x, lam: (sp.csc_matrix([[2.0 * x[0]]]), np.ones(1)),
    )


def exp_fold(with_f_lam=True):
    """x2 − e^(−x1) = 0, λ − x1 x2 = 0: λ = x1 e^(−x1), a fold at x = (1, 1/e), λ = 1/e."""

    def residual(x, lam):
        return np.array([x[1] - math.exp(-x[0]), lam - x[0] * x[1]])

    def jacobian(x, lam):
        f_x = sp.csc_matrix([[math.exp(-x[0]), 1.0], [-x[1], -x[0]]])
        return f_x, (np.array([0.0, 1.0]) if with_f_lam else None)

    return System(residual, jacobian)


def scalar_pitchfork():
    """λ x − x³ = 0: the trivial branch x = 0 and x² = λ meet at λ = 0."""
    return System(
        lambda x, lam: lam * x - x**3,
        lambda x, lam: (sp.csc_matrix([[lam - 3.0 * x[0] ** 2]]), x.copy()),
    )


class AllenCahn:
    """u'' + λ (u − u³) = 0 on (0, π), u = 0 at both ends, n interior nodes (second-order
    differences).  Branch points on u = 0 at the eigenvalues of −d²/dx² discretised,
    λ_k = (2/h²)(1 − cos kh); mode k is mirror-symmetric about π/2 for odd k and
    antisymmetric for even k.  Near λ_k the new branch has λ ≈ λ_k (1 + 3a²/4), a = max|u|
    (supercritical)."""

    def __init__(self, n=250):
        self.n = n
        self.h = h = math.pi / (n + 1)
        self.grid = h * np.arange(1, n + 1)
        self.d2 = sp.diags([1.0, -2.0, 1.0], [-1, 0, 1], shape=(n, n), format="csc") / h**2
        m = n // 2
        i = np.arange(m)
        # the mirror-antisymmetric combinations (u_i − u_{n−1−i}) / √2
        self.anti = sp.csc_matrix(
            (np.r_[np.ones(m), -np.ones(m)] / math.sqrt(2), (np.r_[i, n - 1 - i], np.r_[i, i])),
            shape=(n, m),
        )
        self.system = System(self.residual, self.jacobian)
        # W-norm of x ≈ the rms of u over (0, π)
        self.weight = math.sqrt(h / math.pi)

    def lam_k(self, k):
        return 2.0 / self.h**2 * (1.0 - math.cos(k * self.h))

    def residual(self, u, lam):
        return self.d2 @ u + lam * (u - u**3)

    def jacobian(self, u, lam):
        return (self.d2 + sp.diags(lam * (1.0 - 3.0 * u**2))).tocsc(), u - u**3

    def largest_growth(self, point):
        """The largest eigenvalue of F_x (the dynamics u_t = F): a stability test."""
        return float(np.linalg.eigvalsh(point.jac.toarray())[-1])

    def largest_growth_anti(self, point):
        """The same within the mirror-antisymmetric sector."""
        a = (self.anti.T @ point.jac @ self.anti).toarray()
        return float(np.linalg.eigvalsh(a)[-1])


# ----------------------------------------------------------------------------------------
# folds
# ----------------------------------------------------------------------------------------
def test_scalar_fold_is_located_and_passed():
    br = continue_branch(
        scalar_fold(), np.array([1.0]), 0.0, Settings(ds=0.1, lam_min=-1.0, max_steps=200)
    )
    assert br.status == "bound"
    (fold,) = br.specials("fold")
    assert fold.status == "located"
    assert abs(fold.lam - 1.0) < 1e-8
    assert abs(fold.x[0]) < 1e-4
    # both halves of the branch, every point on it
    assert br.x.max() > 0.9 and br.x.min() < -1.4
    assert np.allclose(br.x[:, 0] ** 2 + br.lam - 1.0, 0.0, atol=1e-10)
    assert np.any(br.tangent_lam > 0) and np.any(br.tangent_lam < 0)
    # the run ends on the bound, solved there exactly
    (end,) = br.specials("bound")
    assert end.lam == -1.0 and abs(end.x[0] + math.sqrt(2.0)) < 1e-10
    assert br.lam[-1] == -1.0


def test_two_dimensional_fold_and_targets_on_both_halves():
    br = continue_branch(
        exp_fold(),
        np.array([0.1, 0.9]),
        0.1,
        Settings(ds=0.05, lam_min=0.05, targets=(0.2,), max_steps=300),
    )
    assert br.status == "bound"
    (fold,) = br.specials("fold")
    assert abs(fold.lam - math.exp(-1.0)) < 1e-8
    assert np.allclose(fold.x, [1.0, math.exp(-1.0)], atol=1e-4)
    # λ = 0.2 is crossed once on each half: x1 = −W(−0.2) on the two real branches of W
    targets = br.specials("target")
    assert [t.lam for t in targets] == [0.2, 0.2]
    exact = sorted(-lambertw(-0.2, k).real for k in (0, -1))
    assert np.allclose(sorted(t.x[0] for t in targets), exact, atol=1e-10)


def test_a_target_on_the_bound_is_solved_there():
    """A target equal to a bound of the run (a grid's smallest radius at the ring's
    R_SMALLEST) is a target point too, at the exact λ, beside the bound's end point."""
    br = continue_branch(
        exp_fold(),
        np.array([0.1, 0.9]),
        0.1,
        Settings(ds=0.05, lam_min=0.05, targets=(0.05, 0.2), max_steps=300),
    )
    assert br.status == "bound"
    targets = br.specials("target")
    assert [t.lam for t in targets] == [0.2, 0.2, 0.05]
    # on the far side of the fold, x1 = −W₋₁(−0.05) at λ = 0.05
    assert targets[-1].x[0] == pytest.approx(-lambertw(-0.05, -1).real, abs=1e-10)
    assert br.specials("bound")[0].lam == 0.05


def test_finite_difference_f_lam_fallback_gives_the_same_fold():
    settings = Settings(ds=0.05, lam_min=0.05, max_steps=300)
    exact = continue_branch(exp_fold(True), np.array([0.1, 0.9]), 0.1, settings)
    fd = continue_branch(exp_fold(False), np.array([0.1, 0.9]), 0.1, settings)
    assert abs(fd.specials("fold")[0].lam - math.exp(-1.0)) < 1e-8
    assert np.allclose(fd.lam, exact.lam, atol=1e-8)


def test_chord_newton_gives_the_same_fold_with_fewer_jacobians():
    base = exp_fold()
    calls = {"n": 0}

    def jacobian(x, lam):
        calls["n"] += 1
        return base.jacobian(x, lam)

    sysm = System(base.residual, jacobian)
    found = {}
    for newton in ("full", "chord"):
        calls["n"] = 0
        settings = Settings(newton=newton, ds=0.05, lam_min=0.05, target_newton=5)
        br = continue_branch(sysm, np.array([0.1, 0.9]), 0.1, settings)
        assert br.status == "bound"
        found[newton] = (br.specials("fold")[0].lam, calls["n"] / br.lam.size)
    assert abs(found["chord"][0] - math.exp(-1.0)) < 1e-8
    # Jacobians per point: about 1 (the tangent's) with chord, 1 + iterations with full
    assert found["chord"][1] < 0.6 * found["full"][1]


def test_natural_mode_stops_at_the_fold():
    br = continue_branch(
        scalar_fold(), np.array([1.0]), 0.0, Settings(mode="natural", ds=0.1, lam_min=-1.0)
    )
    assert br.status == "step_too_small"
    assert 0.999 < br.lam[-1] <= 1.0
    assert np.all(np.diff(br.lam) > 0)  # never turns back
    assert np.all(br.x[:, 0] > 0.0)
    assert np.allclose(br.x[:, 0] ** 2 + br.lam - 1.0, 0.0, atol=1e-10)
    assert not br.specials("fold")


# ----------------------------------------------------------------------------------------
# pitchforks and branch switching
# ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["arclength", "natural"])
def test_scalar_pitchfork_branch_point(mode):
    br = continue_branch(
        scalar_pitchfork(), np.array([0.0]), -1.0, Settings(mode=mode, ds=0.1, lam_max=1.0)
    )
    assert br.status == "bound"
    (bp,) = br.specials("branch_point")
    assert bp.status == "located"
    assert abs(bp.lam) < 1e-8


@pytest.mark.parametrize("amplitude", [0.01, -0.01])
def test_scalar_pitchfork_switch_follows_x2_equals_lambda(amplitude):
    sysm = scalar_pitchfork()
    trivial = continue_branch(sysm, np.array([0.0]), -1.0, Settings(ds=0.1, lam_max=1.0))
    bp = trivial.specials("branch_point")[0]
    new = switch_branch(sysm, bp, Settings(ds=0.05, lam_max=1.0), amplitude=amplitude)
    assert new.status == "bound"
    x = new.x[:, 0]
    assert np.all(np.sign(x) == np.sign(amplitude))
    assert np.allclose(x**2, new.lam, atol=1e-10)
    assert np.all(new.lam > 0.0)  # supercritical
    assert abs(x[-1]) == pytest.approx(1.0, abs=1e-10)


def test_allen_cahn_branch_points_and_sector_test_function():
    ac = AllenCahn(250)
    br = continue_branch(
        ac.system,
        np.zeros(ac.n),
        0.5,
        Settings(ds=0.2, ds_max=0.5, lam_max=10.0, x_weight=ac.weight),
        tests={"anti": ac.largest_growth_anti},
    )
    assert br.status == "bound"
    bps = br.specials("branch_point")
    assert [bp.status for bp in bps] == ["located"] * 3
    for k, bp in enumerate(bps, start=1):
        assert abs(bp.lam - ac.lam_k(k)) < 1e-6
    # the antisymmetric sector loses stability at λ_2 only
    (zero,) = br.specials("zero", "anti")
    assert zero.status == "located"
    assert abs(zero.lam - ac.lam_k(2)) < 1e-6
    assert abs(zero.tests["anti"]) < 1e-6


def test_allen_cahn_switch_in_the_antisymmetric_sector():
    ac = AllenCahn(250)
    settings = Settings(ds=0.2, ds_max=0.5, lam_max=4.5, x_weight=ac.weight)
    trivial = continue_branch(ac.system, np.zeros(ac.n), 0.5, settings)
    bp = trivial.specials("branch_point")[1]
    assert abs(bp.lam - ac.lam_k(2)) < 1e-6
    new = switch_branch(
        ac.system,
        bp,
        Settings(ds=0.02, ds_max=0.1, lam_max=bp.lam + 1.0, x_weight=ac.weight),
        amplitude=0.02,
        basis=ac.anti,
    )
    assert new.status == "bound"
    amp = np.max(np.abs(new.x), axis=1)
    assert np.all(amp > 0.01)
    assert np.all(new.lam > bp.lam)  # supercritical
    # the shape: antisymmetric about π/2, one interior zero (mode 2)
    u = new.x[-1]
    assert np.allclose(u, -u[::-1], atol=1e-10)
    assert np.count_nonzero(np.diff(np.sign(u[np.abs(u) > 1e-12]))) == 1
    # the curvature of the pitchfork: λ − λ_2 ≈ (3/4) λ_2 a² for small a
    small = amp < 0.15
    assert np.count_nonzero(small) >= 2
    ratio = (new.lam[small] - ac.lam_k(2)) / (ac.lam_k(2) * amp[small] ** 2)
    assert np.allclose(ratio, 0.75, rtol=0.03)
    assert np.allclose(
        [np.max(np.abs(ac.residual(x, lam))) for x, lam in zip(new.x, new.lam)], 0.0, atol=1e-9
    )


def test_null_vector_in_a_sector_is_the_discrete_mode():
    ac = AllenCahn(120)
    lam = ac.lam_k(2)
    jac, _ = ac.jacobian(np.zeros(ac.n), lam)
    phi = null_vector(jac, basis=ac.anti)
    mode = np.sin(2 * ac.grid)
    mode /= np.linalg.norm(mode)
    assert abs(abs(phi @ mode) - 1.0) < 1e-10
    assert phi[np.argmax(np.abs(phi))] > 0
    # without the sector, next to λ_1 the null vector is mode 1
    jac1, _ = ac.jacobian(np.zeros(ac.n), ac.lam_k(1))
    mode1 = np.sin(ac.grid) / np.linalg.norm(np.sin(ac.grid))
    assert abs(null_vector(jac1) @ mode1 - 1.0) < 1e-10


# ----------------------------------------------------------------------------------------
# test functions
# ----------------------------------------------------------------------------------------
def test_stability_change_is_located():
    ac = AllenCahn(100)
    br = continue_branch(
        ac.system,
        np.zeros(ac.n),
        0.5,
        Settings(ds=0.3, ds_max=0.5, lam_max=2.0, x_weight=ac.weight, locate_tol=1e-9),
        tests={"growth": ac.largest_growth},
    )
    (zero,) = br.specials("zero", "growth")
    assert abs(zero.lam - ac.lam_k(1)) < 1e-6
    assert np.all(br.tests["growth"][br.lam < ac.lam_k(1)] < 0)
    assert np.all(br.tests["growth"][br.lam > ac.lam_k(1)] > 0)


def test_user_test_function_zero_and_a_jump():
    br = continue_branch(
        exp_fold(),
        np.array([0.1, 0.9]),
        0.1,
        Settings(ds=0.05, lam_min=0.05, max_steps=300),
        tests={"x1": lambda p: p.x[0] - 2.0, "pole": lambda p: 1.0 / (p.x[0] - 0.5)},
    )
    (zero,) = br.specials("zero", "x1")
    assert zero.status == "located"
    assert abs(zero.lam - 2.0 * math.exp(-2.0)) < 1e-8
    assert abs(zero.x[0] - 2.0) < 1e-8
    (jump,) = br.specials("zero", "pole")
    assert jump.status == "discontinuous"


def test_a_location_iterate_evaluates_only_the_test_it_locates():
    """The other test functions of a location iterate (growth rates from an eigenvalue
    problem, in the filament systems) are not computed; the branch's points and the
    located point still have all of them."""
    seen = {"x1": [], "other": []}

    def x1(p):
        seen["x1"].append(p.lam)
        return p.x[0] - 2.0

    def other(p):
        seen["other"].append(p.lam)
        return p.x[1] + 1.0

    br = continue_branch(
        exp_fold(),
        np.array([0.1, 0.9]),
        0.1,
        Settings(ds=0.05, lam_min=0.05, max_steps=300),
        tests={"x1": x1, "other": other},
    )
    (zero,) = br.specials("zero", "x1")
    assert abs(zero.x[0] - 2.0) < 1e-8
    assert len(seen["x1"]) > len(seen["other"]) + 3  # the iterates: x1 only
    assert abs(zero.tests["other"] - (zero.x[1] + 1.0)) < 1e-15
    assert len(br.tests["other"]) == br.lam.size


# ----------------------------------------------------------------------------------------
# step control, start, restart, result
# ----------------------------------------------------------------------------------------
def test_rejected_points_halve_the_step_and_the_branch_completes():
    limit = 0.03
    seen = []

    def check(new, prev):
        seen.append(new.s - prev.s)
        return "step too long" if new.s - prev.s > limit else None

    br = continue_branch(
        scalar_fold(),
        np.array([1.0]),
        0.0,
        Settings(ds=0.2, ds_max=0.2, lam_min=-1.0, max_steps=500),
        check=check,
    )
    assert br.status == "bound"
    assert br.rejected > 0
    assert np.all(np.diff(br.s)[:-1] <= limit * (1 + 1e-12))
    # a rejection halves: the first attempts were 0.2, 0.1, 0.05, 0.025
    assert seen[:4] == pytest.approx([0.2, 0.1, 0.05, 0.025])
    assert abs(br.specials("fold")[0].lam - 1.0) < 1e-8


def test_a_check_that_rejects_everything_ends_the_run():
    br = continue_branch(
        scalar_fold(),
        np.array([1.0]),
        0.0,
        Settings(ds=0.1, ds_min=1e-4),
        check=lambda new, prev: "bad shape",
    )
    assert br.status == "step_too_small"
    assert "bad shape" in br.message
    assert br.lam.size == 1
    assert br.rejected == 10  # 0.1 / 2^10 < 1e-4


def test_start_failure_and_restart_from_the_last_point():
    bad = continue_branch(
        System(
            lambda x, lam: x**2 + lam + 1.0,
            lambda x, lam: (sp.csc_matrix([[2.0 * x[0]]]), np.ones(1)),
        ),
        np.array([1.0]),
        0.0,
    )
    assert bad.status == "start_failed" and bad.last is None
    first = continue_branch(scalar_fold(), np.array([1.0]), 0.0, Settings(ds=0.1, max_steps=5))
    assert first.status == "max_steps" and first.lam.size == 6
    more = continue_branch(
        scalar_fold(),
        first.last.x,
        first.last.lam,
        Settings(ds=0.1, lam_min=-1.0),
        tangent=first.last.tangent,
    )
    assert more.newton[0] == 0 and more.lam[0] == first.lam[-1]
    assert more.status == "bound" and len(more.specials("fold")) == 1


def test_the_run_can_stop_at_a_special_point():
    br = continue_branch(
        exp_fold(),
        np.array([0.1, 0.9]),
        0.1,
        Settings(ds=0.05, lam_min=0.05, stop_at=("x1",)),
        tests={"x1": lambda p: p.x[0] - 0.5},
    )
    assert br.status == "stopped"
    assert abs(br.x[-1, 0] - 0.5) < 1e-8 and br.lam[-1] == br.last.lam
    assert [q.kind for q in br.special] == ["zero"]
    folded = continue_branch(
        scalar_fold(), np.array([1.0]), 0.0, Settings(ds=0.1, stop_at=("fold",))
    )
    assert folded.status == "stopped" and abs(folded.lam[-1] - 1.0) < 1e-8


def test_weights_scale_the_arclength():
    # with w_x = 0 the arclength is |Δλ| / ... : steps in λ equal to the arclength
    br = continue_branch(
        scalar_pitchfork(),
        np.array([0.0]),
        -1.0,
        Settings(ds=0.1, ds_max=0.1, lam_max=-0.5, x_weight=0.0, lam_weight=2.0),
    )
    assert np.allclose(np.diff(br.lam)[:-1], 0.05)  # w_λ Δλ = ds


def test_branch_as_xarray():
    br = continue_branch(
        scalar_fold(),
        np.array([1.0]),
        0.0,
        Settings(ds=0.1, lam_min=-1.0),
        tests={"x": lambda p: p.x[0]},
        reduce=lambda x, lam: {"x2": float(x[0] ** 2)},
    )
    ds = br.to_xarray()
    assert ds.sizes["point"] == br.lam.size and ds.sizes["dof"] == 1
    assert np.allclose(ds["x2"], br.x[:, 0] ** 2)
    assert list(ds["special_kind"].values) == [p.kind for p in br.special]
    assert ds.attrs["status"] == "bound"

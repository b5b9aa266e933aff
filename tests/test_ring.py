"""The ring filament (Sec. 4), checked against physics known independently of the code:
the paper's statements, exact limits (Eq. 25, the two-cap limits, the mirror symmetry of
the halves) and the agreement of independent force measures."""

import json
import math

import numpy as np
import pytest

from vesicle import cli
from vesicle.errors import ParameterError
from vesicle.filaments import special_points
from vesicle.filaments.ring import analyse, free_shape, linear_stability, relax_ring, shape_class
from vesicle.filaments.ring import branches as ring_branches
from vesicle.model.datasets import STATUS_FLAGS, status_code
from vesicle.model.dynamics import Problem
from vesicle.model.geometry import Contour
from vesicle.model.limits import ring_limits, two_caps
from vesicle.model.shapes import sphere
from vesicle.solvers.integrators import fast

N = 48
V = 0.7
GRID = np.round(np.arange(0.05, 1.301, 0.05), 10)
CONVERGED = status_code("converged")


@pytest.fixture(scope="module")
def branches():
    """The ring's branch file at v = 0.7, N = 48, with states at the radii of GRID."""
    return ring_branches.compute(V, n=N, targets=GRID)


@pytest.fixture(scope="module")
def points(branches):
    return special_points.ring_points(branches)


@pytest.fixture(scope="module")
def prolate(branches):
    return ring_branches.grid(branches, GRID, ["prolate"])["prolate"]


@pytest.fixture(scope="module")
def oblate(branches):
    return ring_branches.grid(branches, GRID, ["oblate"])["oblate"]


def _at(ds, r):
    return ds.sel(r=r, method="nearest", tolerance=1e-9)


# ------------------------------------------------------------------------- free shapes


def test_free_prolate_has_waist_and_paper_radius():
    """Sec. 4: the free prolate at v = 0.7 has r ≈ 0.42 at the equator and C2 < 0 there."""
    res = free_shape(V, "prolate", N)
    geo = res.geometry
    assert res.converged
    assert geo.equator_radius == pytest.approx(0.42, abs=0.01)
    assert geo.c2[N // 2] < 0.0
    assert shape_class(geo) == "prolate"
    assert linear_stability(res).stable == 1


def test_free_oblate_is_metastable_at_paper_radius():
    """Sec. 4: the force-free oblate has r = 1.23 and a little more energy than the prolate."""
    obl = free_shape(V, "oblate", N)
    pro = free_shape(V, "prolate", N)
    assert obl.geometry.equator_radius == pytest.approx(1.23, abs=0.01)
    assert shape_class(obl.geometry) == "oblate"
    assert 0.0 < obl.energy - pro.energy < 0.1
    assert linear_stability(obl).stable == 1


# ------------------------------------------------------------------- linear stability


@pytest.mark.parametrize("p", [0.0, -20.0])
def test_stability_reproduces_eq25_on_the_sphere(p):
    """The growth rates of the linearised constrained dynamics at the sphere (fixed area,
    pressure p) are M_rr = −(l+2)(l−1)(l(l+1) − p/2) of Eq. 25, even l symmetric."""
    res = fast(Problem(mode="area_pressure", pressure=p), sphere(32))
    st = linear_stability(res)
    for j, l in enumerate((2, 3, 4)):
        assert st.rates[j] == pytest.approx(-(l + 2) * (l - 1) * (l * (l + 1) - p / 2), rel=5e-3)
        assert st.parity[j] == (1 if l % 2 == 0 else -1)
    assert st.stable == 1


@pytest.mark.parametrize("case", ["sphere", "ring"])
def test_reduced_pencil_keeps_the_finite_spectrum(case):
    """The eigenvalues of the reduced pencil (the algebraic rows solved by a null-space
    basis) are the finite eigenvalues of the whole pencil, solved here directly by QZ."""
    import scipy.linalg as sla

    from vesicle.solvers import sectors as mirror

    if case == "sphere":
        res = fast(Problem(mode="area_pressure", pressure=-20.0), sphere(24))
    else:
        res = relax_ring(Problem(v=V, ring=1.0), "prolate", n=24)
    jac, b, _ = mirror._pencil(res.problem, res.contour, res.multipliers, 1e-7)
    alpha, beta = sla.eig(-jac, b, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-9 * np.abs(alpha)
    whole = np.sort((alpha[finite] / beta[finite]).real)
    reduced = np.sort(mirror._finite_eigenvalues(-jac, b))
    assert reduced.size == whole.size
    scale = float(np.max(np.abs(whole)))
    np.testing.assert_allclose(reduced, whole, rtol=1e-6, atol=1e-9 * scale)


def test_a_continuation_point_keeps_its_jacobian_for_its_stability(monkeypatch):
    """The growth rates of a state of the continuation system are those of
    linear_stability on its Result, from the Jacobian the point already has (one
    finite-difference Jacobian per point, not two)."""
    from vesicle.filaments import ring
    from vesicle.model.gauge import RING
    from vesicle.solvers import sectors as mirror

    res = relax_ring(Problem(v=V, ring=1.0), "prolate", n=24)
    sysr = ring._RingSystem(V, 24, 1e-8, RING)
    x = sysr.x_of(res)
    sysr.jacobian(x, 1.0)
    calls = []
    original = mirror.FastSystem.jacobian
    monkeypatch.setattr(
        mirror.FastSystem,
        "jacobian",
        lambda self, *a, **k: calls.append(1) or original(self, *a, **k),
    )
    mine = sysr.stability(x, 1.0)
    assert not calls  # the point's Jacobian was used
    direct = linear_stability(sysr.result(x, 1.0))
    assert calls  # computed afresh
    scale = float(np.max(np.abs(direct.rates)))
    np.testing.assert_allclose(mine.rates, direct.rates, rtol=1e-6, atol=1e-9 * scale)
    np.testing.assert_array_equal(mine.parity, direct.parity)


def test_antisymmetric_growth_rate_matches_a_dynamic_run(prolate):
    """Held at mid-arclength (the default model) the prolate is stable at r = 1 in every
    mode; held on the parallel that halves the area it is unstable to a
    mirror-antisymmetric mode (stable within the symmetric sector), and a small
    antisymmetric kick grows in a time-accurate run at the predicted rate."""
    assert int(_at(prolate, 0.6).stable) == 1
    assert int(_at(prolate, 1.0).stable) == 1
    res = relax_ring(Problem(v=V, ring=1.0, ring_model="area"), "prolate", n=40)
    st = linear_stability(res)
    assert st.stable == 0 and st.stable_symmetric == 1
    rate = linear_stability(res).growth_rate
    assert rate > 0
    geo = res.geometry
    s = np.linspace(-1.0, 1.0, geo.n + 1)
    w = 1e-5 * np.sin(0.5 * math.pi * s)  # odd about the equator
    n_r, n_z = geo.normal
    start = Contour(geo.rho + w * n_r, geo.z + w * n_z)
    ts, amp = [], []

    def obs(t, rho, z, lam):
        ts.append(t)
        amp.append(np.max(np.abs(rho - rho[::-1])))

    t_end = 3.0 / rate
    fast(
        res.problem,
        start,
        multipliers=res.multipliers,
        dt_fixed=t_end / 300,
        max_time=t_end,
        stop_at_tol=False,
        observer=obs,
    )
    ts, amp = np.array(ts), np.array(amp)
    late = ts > 1.0 / rate
    measured = np.polyfit(ts[late], np.log(amp[late]), 1)[0]
    assert measured == pytest.approx(rate, rel=0.1)


# ------------------------------------------------------------------------ the branches


def test_both_branches_exist_at_r_one_with_the_crossing_between(prolate, oblate, points):
    """Sec. 4: prolate and oblate shapes coexist around r = 1 at v = 0.7; the prolate is
    lower below the crossing r_c = 0.96 and higher above it."""
    for ds, code in ((prolate, 0), (oblate, 1)):
        for r in (0.9, 1.0):
            point = _at(ds, r)
            assert int(point.status) == CONVERGED
            assert int(point.branch) == code
    assert float(_at(prolate, 0.9).energy) < float(_at(oblate, 0.9).energy)
    assert float(_at(prolate, 1.0).energy) > float(_at(oblate, 1.0).energy)
    assert points["r_c"] == pytest.approx(0.96, abs=0.02)


def test_energy_grows_with_r_on_the_prolate(prolate):
    """Sec. 4: the energy and the force grow with r from the free prolate."""
    r = prolate["r"].values
    sel = (r >= 0.45) & (r <= 0.9)
    assert np.all(np.diff(prolate["energy"].values[sel]) > 0)
    assert np.all(prolate["force"].values[sel] > 0)


def test_prolate_branch_ends_and_is_never_replaced(prolate, points):
    """Past the end of the prolate branch no point is stored as a converged prolate, and
    no converged point of the followed branch carries the other label."""
    ok = prolate["status"].values == CONVERGED
    assert np.all(prolate["branch"].values[ok] == 0)
    end = points["prolate_fold"]
    assert 1.15 < end < 1.22
    beyond = prolate["r"].values > end
    lost = {status_code(s) for s in ("branch_lost", "infeasible")}
    assert set(prolate["status"].values[beyond].tolist()) <= lost
    # the force-free (energy-maximum) prolate, the paper's r = 1.14
    assert points["prolate_force_zero"] == pytest.approx(1.14, abs=0.01)


def test_oblate_branch_lower_end(oblate, points):
    ok = oblate["status"].values == CONVERGED
    assert np.all(oblate["branch"].values[ok] == 1)
    end = points["oblate_end"]
    assert 0.5 < end < 0.65
    assert np.all(oblate["status"].values[oblate["r"].values < end] != CONVERGED)


def test_each_side_of_a_branch_ends_at_its_located_fold(branches, points, prolate, oblate):
    """The first pass stops at the fold (located, not the last of a halving cascade), and
    the grid radii past it are not of the branch."""
    assert points["prolate_upper_end_reason"] == "fold"
    assert points["oblate_end_reason"] == "fold"
    assert "continuation" in branches.attrs
    assert points["prolate_fold"] == pytest.approx(1.1837, abs=1e-3)
    assert points["oblate_fold"] == pytest.approx(0.5714, abs=1e-3)
    past = prolate["r"].values > points["prolate_fold"]
    assert np.all(prolate["status"].values[past] != CONVERGED)
    past = oblate["r"].values < points["oblate_fold"]
    assert np.all(oblate["status"].values[past] != CONVERGED)


def test_relax_ring_past_the_fold_is_branch_lost():
    """A radius past the prolate's fold is not on the prolate branch: relax_ring says so,
    naming the fold, and stores where a solve there went (the oblate); its path is the
    continuation from the force-free shape to the fold."""
    res = relax_ring(Problem(v=V, ring=1.2), "prolate", n=N)
    assert res.status == "branch_lost"
    assert "fold" in res.message
    assert shape_class(res.geometry) == "oblate"
    path = res.history["ring_path_r"]
    assert path[0] == pytest.approx(0.425, abs=1e-3)
    assert path.max() == pytest.approx(1.1837, abs=1e-3)
    assert res.history["ring_path_energy"].size == path.size


def test_relax_ring_reaches_the_radius_exactly():
    res = relax_ring(Problem(v=V, ring=0.75), "oblate", n=N)
    assert res.converged
    assert res.geometry.rho[N // 2] == pytest.approx(0.75, abs=1e-10)
    assert shape_class(res.geometry) == "oblate"
    assert res.history["ring_path_r"][-1] == pytest.approx(0.75, abs=1e-12)


# ---------------------------------------------------------------------------- forces


def test_multiplier_equals_twice_the_energy_derivative():
    """f = F R0/(4πκ) with E in 8πκ: the multiplier equals 2 dE/dr (centred difference of
    independent solves), before the force maximum."""
    for r in (0.6, 0.8):
        mid = relax_ring(Problem(v=V, ring=r), "prolate", n=N)
        up = relax_ring(Problem(v=V, ring=r + 0.004), "prolate", n=N)
        down = relax_ring(Problem(v=V, ring=r - 0.004), "prolate", n=N)
        f_energy = 2.0 * (up.energy - down.energy) / 0.008
        assert analyse(mid)["force"] == pytest.approx(f_energy, rel=1e-3)


def test_branch_force_energy_agrees_before_the_maximum(prolate):
    r = prolate["r"].values
    sel = (r >= 0.5) & (r <= 0.85)
    f = prolate["force"].values[sel]
    fe = prolate["force_energy"].values[sel]
    np.testing.assert_allclose(fe, f, rtol=0.01)


def test_curvature_estimates_of_the_force():
    """Eq. (ring2) as printed estimates dE/dr = f/2 (the kink of H is shared by both sides
    of the ring) and agrees with it only before the force maximum (Fig. 3b); the jump of
    ∂_sH across the ring gives the whole multiplier."""
    n = 96
    for r in (0.6, 0.8):
        info = analyse(relax_ring(Problem(v=V, ring=r), "prolate", n=n), stability=False)
        assert info["force_ring2"] == pytest.approx(info["force"] / 2, rel=0.15)
        assert info["force_kink"] == pytest.approx(info["force"], rel=0.02)
        assert info["z1"] == pytest.approx(3 * 4.7 / n, rel=0.2)
    past = analyse(relax_ring(Problem(v=V, ring=1.05), "prolate", n=n), stability=False)
    assert past["force_ring2"] > 1.3 * past["force"] / 2


# -------------------------------------------------------------------- geometric limits


def test_ring_outside_the_limits_is_refused():
    _, r_max = ring_limits(V)
    with pytest.raises(ParameterError) as err:
        relax_ring(Problem(v=V, ring=1.33), "prolate", n=N)
    assert err.value.name == "r"
    assert f"{r_max:.6g}" in str(err.value)
    r_min, _ = ring_limits(0.8)
    with pytest.raises(ParameterError) as err:
        relax_ring(Problem(v=0.8, ring=0.4), "prolate", n=N)
    assert err.value.name == "r"
    assert f"{r_min:.6g}" in str(err.value)


def test_infeasible_radii_are_flagged_not_raised():
    ds = ring_branches.on_grid(0.8, [0.3, 0.6, 1.35], init="prolate", n=32)
    codes = ds["status"].values
    assert codes[0] == codes[2] == status_code("infeasible")
    assert codes[1] == CONVERGED


# ------------------------------------------------------------------- shrinking the ring


def test_shrinking_ring_below_two_spheres_volume_tends_to_two_spheres(prolate):
    """v < 1/√2: the ring can close; the shape tends to two almost spherical halves, each
    of reduced volume √2 v ≈ 0.99, with E → 2 (Sec. 4)."""
    r = prolate["r"].values
    sel = (r <= 0.4) & (prolate["status"].values == CONVERGED)
    e = prolate["energy"].values[sel]
    assert sel[0]  # r = 0.05 reached
    assert np.all(np.diff(e) < 0)  # E falls as r grows toward the free shape
    e0 = e[0] - r[0] * (e[1] - e[0]) / (r[1] - r[0])  # linear extrapolation to r = 0
    assert e0 == pytest.approx(2.0, abs=0.05)
    # the upper half, cut at the ring
    rho = prolate["rho"].values[0]
    z = prolate["z"].values[0]
    m = N // 2
    up_r, up_z = rho[m:], z[m:]
    mid_r = 0.5 * (up_r[1:] + up_r[:-1])
    area = 2 * math.pi * np.sum(mid_r * np.hypot(np.diff(up_r), np.diff(up_z)))
    vol = math.pi * np.sum(0.5 * (up_r[1:] ** 2 + up_r[:-1] ** 2) * np.diff(up_z))
    v_half = vol / (4 * math.pi / 3 * (area / (4 * math.pi)) ** 1.5)
    assert v_half == pytest.approx(math.sqrt(2) * V, abs=0.01)
    assert v_half == pytest.approx(0.99, abs=0.01)


def test_ring_stops_at_two_joined_caps_above_two_spheres_volume():
    """v > 1/√2: the ring cannot close; shrinking it ends at r_min, where the vesicle is two
    joined spherical caps (poles at ±x of the two-cap limit)."""
    v = 0.8
    r_min, _ = ring_limits(v)
    caps = two_caps(v, "min")
    ds = ring_branches.on_grid(v, [r_min + 5e-4, 0.44, 0.46, 0.5], init="prolate", n=N)
    assert np.all(ds["status"].values == CONVERGED)
    f = ds["force"].values
    assert np.all(np.diff(f) > 0)  # the inward force grows without bound toward r_min
    assert f[0] < 50 * f[-1] < 0
    assert float(ds["pole_distance"][0]) == pytest.approx(2 * caps.height, rel=0.03)


# ------------------------------------------------------------------------ the dataset


def test_dataset_is_self_describing(prolate):
    for name in list(prolate.data_vars) + list(prolate.coords):
        attrs = prolate[name].attrs
        assert "units" in attrs and "long_name" in attrs, name
    for key in ("N", "tol", "v", "init", "git_commit"):
        assert key in prolate.attrs
    assert prolate.attrs["N"] == N and prolate.attrs["init"] == "prolate"
    assert prolate["status"].attrs["flag_meanings"].split() == list(STATUS_FLAGS)
    for name in ("branch", "stable", "status"):
        assert prolate[name].dtype == np.int8
    assert prolate["rho"].dims == ("r", "s")


def test_cli_reports_the_ring_quantities(capsys):
    code = cli.main(
        ["relax", "--v", "0.7", "--ring", "0.6", "--init", "prolate", "--n", "32", "--json"]
    )
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("force", "force_ring2", "z1", "branch", "equator_radius"):
        assert key in out
    assert out["branch"] == "prolate"
    assert out["equator_radius"] == pytest.approx(0.6, abs=1e-8)

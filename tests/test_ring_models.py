"""The ring's models (pinned, area, sliding) as constraints of the problem: refused when
invalid, geometric (the exact arclength, area and tangent of a sphere, the same states and
stability on equal chords and on the adaptive gauge) and the same on symmetric states."""

import json
import math

import numpy as np
import pytest

from vesicle import cli
from vesicle.errors import ParameterError
from vesicle.filaments import ring
from vesicle.filaments.ring import branches as ring_branches
from vesicle.model import ring_models
from vesicle.model.dynamics import Problem
from vesicle.model.gauge import DEFAULT, EQUAL
from vesicle.model.geometry import Geometry
from vesicle.solvers.sectors import linear_stability

V = 0.7


# ------------------------------------------------------------------------ invalid values
def test_an_unknown_model_is_refused_everywhere():
    with pytest.raises(ParameterError, match=r"ring_model.*pinned, area, sliding"):
        Problem(v=V, ring=1.0, ring_model="glued")
    with pytest.raises(ParameterError, match="model"):
        ring_branches.compute(V, n=24, model="glued")
    with pytest.raises(ParameterError, match="ring_model"):
        ring.free_shape(V, "prolate", 24, ring_model="glued")
    with pytest.raises(ParameterError, match="ring_offset"):
        Problem(v=V, ring=1.0, ring_model="sliding", ring_offset=0.1)


@pytest.mark.parametrize(
    "argv",
    [
        ["relax", "--v", "0.7", "--ring", "1.0", "--ring-model", "glued"],
        ["relax", "--v", "0.7", "--ring-model", "area"],
        ["boundaries", "ring", "--v", "0.7", "--ring-model", "glued"],
        ["branch", "ring", "--v", "0.7", "--ring-model", "glued"],
        ["branch", "rod", "--v", "0.7", "--ring-model", "area"],
    ],
)
def test_the_command_line_names_the_flag(argv, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--ring-model" in err[0]


# ------------------------------------------------------------------ geometric positions
def _graded_sphere(n: int, a: float):
    """The unit sphere with its nodes placed by the ring's grading of amplitude a (chords
    ∝ exp(aπ cos(π(j + ½)/N))): node N/2 sits at a polar angle θ_m ≠ π/2."""
    w = 1.0 / ring_models.grading(n, a)
    theta = np.concatenate(([0.0], np.cumsum(w))) * math.pi / np.sum(w)
    return Geometry(np.sin(theta), -np.cos(theta)), float(theta[n // 2])


@pytest.mark.parametrize("model", ring_models.MODELS)
def test_position_rows_have_their_exact_gradients(model):
    geo, _ = _graded_sphere(24, 0.15)
    rho, z = geo.rho.copy(), geo.z.copy()
    rng = np.random.default_rng(3)
    rho[1:-1] += 0.01 * rng.standard_normal(23)
    z += 0.01 * rng.standard_normal(25)
    _, gr, gz = ring_models.position(Geometry(rho, z), model)
    h = 1e-6
    for i in range(1, 24):
        for arr, grad in ((rho, gr), (z, gz)):
            up, dn = arr.copy(), arr.copy()
            up[i] += h
            dn[i] -= h
            args_up = (up, z) if arr is rho else (rho, up)
            args_dn = (dn, z) if arr is rho else (rho, dn)
            fd = (
                ring_models.position(Geometry(*args_up), model)[0]
                - ring_models.position(Geometry(*args_dn), model)[0]
            ) / (2 * h)
            assert fd == pytest.approx(grad[i], abs=1e-7)


def test_positions_are_the_sphere_s_arclength_area_and_tangent():
    """On the unit sphere with node N/2 at polar angle θ: arclength below minus above
    2θ − π, area below minus above −4π cos θ (both to second order in Δs: the polygon's
    halves), radial tangent cos θ (to the stencils' fourth order)."""
    errors = {model: [] for model in ring_models.MODELS}
    for n in (24, 48, 96):
        geo, theta = _graded_sphere(n, 0.2)
        exact = {
            "pinned": 2.0 * theta - math.pi,
            "area": -4.0 * math.pi * math.cos(theta),
            "sliding": math.cos(theta),
        }
        for model in ring_models.MODELS:
            errors[model].append(abs(float(ring_models.position(geo, model)[0]) - exact[model]))
    for model, order in (("pinned", 2.0), ("area", 2.0), ("sliding", 3.5)):
        observed = math.log2(errors[model][1] / errors[model][2])
        assert observed > order - 0.2, (model, errors[model])
    assert errors["pinned"][-1] < 1e-3 and errors["area"][-1] < 1e-2


# -------------------------------------------------------------------- symmetric states
@pytest.fixture(scope="module")
def states():
    """The prolate at r = 1 and the oblate at r = 1.15 (N = 40) of every model."""
    out = {}
    for init, r in (("prolate", 1.0), ("oblate", 1.15)):
        for model in ring_models.MODELS:
            out[init, model] = ring.relax_ring(Problem(v=V, ring=r, ring_model=model), init, n=40)
    return out


def test_symmetric_states_are_those_of_every_model(states):
    """At a mirror-symmetric state the three positions coincide (mid-arclength, half the
    area, vertical tangent: the equator), so the state is the same and the model's
    unknowns (the grading a, the tie's μ) vanish."""
    for init in ("prolate", "oblate"):
        ref = states[init, "pinned"]
        for model in ring_models.MODELS:
            res = states[init, model]
            assert res.converged and res.problem.ring_model == model
            np.testing.assert_allclose(res.contour.rho, ref.contour.rho, atol=1e-12)
            np.testing.assert_allclose(res.contour.z, ref.contour.z, atol=1e-12)
            assert abs(res.multipliers[ring_models.SHIFT]) < 1e-12
            assert abs(res.multipliers.get(ring_models.SLIP, 0.0)) < 1e-12


def test_the_models_differ_only_in_the_antisymmetric_sector(states):
    for init in ("prolate", "oblate"):
        rates = {m: linear_stability(states[init, m]) for m in ring_models.MODELS}
        sym = {m: rates[m].growth_rate_symmetric for m in ring_models.MODELS}
        assert max(sym.values()) - min(sym.values()) < 1e-6 * abs(sym["pinned"])
    anti = {m: linear_stability(states["prolate", m]).growth_rate_antisymmetric for m in rates}
    # at r = 1 the prolate is stable when the ring holds mid-arclength, unstable when it
    # holds half the area or slides (docs/ring.md)
    assert anti["pinned"] < -50.0 < 0.0 < anti["area"] < anti["sliding"]


# ------------------------------------------------------------ equal chords and adaptive
@pytest.mark.parametrize("model", ring_models.MODELS)
def test_both_gauges_give_the_same_states_and_rate_signs(model):
    """The ring's position is the model's on any node placement: the energies of the two
    gauges differ by less than the discretisation error (the change from N = 48 to 96),
    and every growth rate of the two sectors has the same sign on both."""
    out = {}
    for gauge in (EQUAL, DEFAULT):
        for init, r in (("prolate", 0.8), ("prolate", 1.1), ("oblate", 1.15)):
            res = ring.relax_ring(Problem(v=V, ring=r, ring_model=model, gauge=gauge), init, n=48)
            out[gauge.kind, init, r] = (res.energy, linear_stability(res))
    fine = ring.relax_ring(Problem(v=V, ring=1.1, ring_model=model), "prolate", n=96).energy
    for key in [k for k in out if k[0] == "equal"]:
        e_eq, st_eq = out[key]
        e_ad, st_ad = out[("adaptive", *key[1:])]
        if key[1:] == ("prolate", 1.1):
            assert abs(e_ad - e_eq) < abs(e_eq - fine)
        assert e_ad == pytest.approx(e_eq, rel=1e-3)
        for par in (1, -1):
            a = st_eq.rates[st_eq.parity == par][:4]
            b = st_ad.rates[st_ad.parity == par][:4]
            assert np.all(np.sign(a) == np.sign(b)), (key, par, a, b)
            np.testing.assert_allclose(a, b, rtol=2e-2)


def _leave_symmetry(res, amplitude=0.02, periods=8.0):
    """A state reached from ``res`` kicked along its least stable antisymmetric mode: the
    time-accurate dynamics for ``periods`` e-folding times, then Newton's method."""
    from vesicle.model.geometry import Contour
    from vesicle.solvers.integrators import fast
    from vesicle.solvers.sectors import least_stable_mode

    mode = least_stable_mode(res, -1)
    c = res.contour
    start = Contour(c.rho + amplitude * mode.rho, c.z + amplitude * mode.z)
    lam = {k: v + amplitude * mode.multipliers[k] for k, v in res.multipliers.items()}
    t_end = periods / abs(mode.rate)
    run = fast(
        res.problem, start, multipliers=lam, dt_fixed=t_end / 200, max_time=t_end, stop_at_tol=False
    )
    return mode, fast(res.problem, run.contour, multipliers=run.multipliers, dt0=t_end / 200)


def test_the_pinned_ring_on_equal_chords_is_the_paper_s_scheme():
    """On equal chords the polygon's mid-length is node N/2 itself: the grading stays zero
    in an asymmetric state, which is the paper's equal-chord scheme with the ring on the
    middle node, held there by the tie's tangential force."""
    res = ring.relax_ring(Problem(v=V, ring=1.0, ring_model="pinned"), "oblate", n=40)
    mode, out = _leave_symmetry(res)
    assert mode.rate > 0.0 and out.converged
    g = out.geometry
    assert np.max(np.abs(g.rho - g.rho[::-1])) > 0.1  # far from the mirror symmetry
    assert out.energy < res.energy
    assert abs(out.multipliers[ring_models.SHIFT]) < 1e-12
    assert np.max(g.chords) - np.min(g.chords) < 1e-10
    assert g.rho[20] == pytest.approx(1.0, abs=1e-10)
    # the tie carries the tangential part of the radial ring force: −F t_ρ − μ ∂P/∂τ = 0
    t_rho = float(ring_models.ring_tangent(g))
    assert abs(t_rho) > 0.05 and abs(out.multipliers[ring_models.SLIP]) > 0.1


def test_datasets_and_reports_carry_the_model(capsys):
    """The ring's model is an attribute of every ring dataset: the branch file, its grid
    pieces, its special points, its boundary piece (and a failed one's); boundary pieces
    or grids of different models are not joined, and only the ring takes a model."""
    from vesicle.filaments import special_points
    from vesicle.pipeline import located_boundaries as boundary_curves
    from vesicle.pipeline import sweep

    ds = ring_branches.compute(V, n=24, model="area", inits=("oblate",), folds=0)
    assert ds.attrs["ring_model"] == "area"
    assert special_points.ring_points(ds)["ring_model"] == "area"
    piece = sweep.grid_piece("ring", ds, [1.2], ["oblate"])
    assert json.loads(str(piece["branch_info"].values[0, 0]))["ring_model"] == "area"
    bounds = boundary_curves.from_branches("ring", ds)
    assert bounds.attrs["ring_model"] == "area"
    task = sweep.tasks_for("ring", [0.8], n=24, **sweep.ring_options("ring", "sliding"))[0]
    failed = sweep.failed_branches(task, "stand-in failure")
    assert failed.attrs["ring_model"] == "sliding"
    other = boundary_curves.from_branches("ring", failed)
    assert other.attrs["ring_model"] == "sliding"
    with pytest.raises(ValueError, match="ring models"):
        boundary_curves.assemble([bounds, other])
    with pytest.raises(ValueError, match="ring models"):
        sweep.ring_model_of([ds, failed])
    with pytest.raises(ParameterError, match="ring_model"):
        sweep.ring_options("rod", "area")
    assert (
        cli.main(
            [
                "relax",
                "--v",
                "0.7",
                "--ring",
                "1.2",
                "--init",
                "oblate",
                "--n",
                "24",
                "--ring-model",
                "sliding",
                "--json",
            ]
        )
        == 0
    )
    assert json.loads(capsys.readouterr().out)["ring_model"] == "sliding"


def _antisymmetric_changes(model, n, gauge, inits=ring.BRANCHES):
    from vesicle.filaments import branch_file

    ds = ring_branches.compute(V, n=n, model=model, gauge=gauge, inits=inits)
    out = {}
    for init in inits:
        idx = branch_file.select(ds, init, "zero", "growth_antisymmetric")
        out[init] = [float(ds["r"].values[i]) for i in idx if ds["segment"].values[i] == 0]
    return out


def test_both_gauges_locate_the_same_stability_changes():
    """The fast variant of the test below (N = 24, 48): the pinned prolate's change on
    the two gauges differs by less than its change from N = 24 to 48 (first order); the
    sliding ring's oblate changes stability, on both gauges, at the force-free oblate's
    equator radius (to 1e-4 at N = 48), where the ring's force and with it the stiffness
    of its position vanish."""
    coarse = _antisymmetric_changes("pinned", 24, EQUAL, ("prolate",))["prolate"]
    equal = _antisymmetric_changes("pinned", 48, EQUAL, ("prolate",))["prolate"]
    adaptive = _antisymmetric_changes("pinned", 48, DEFAULT, ("prolate",))["prolate"]
    assert len(coarse) == len(equal) == len(adaptive) == 1
    assert abs(equal[0] - adaptive[0]) < abs(equal[0] - coarse[0])
    r_free = ring.free_shape(V, "oblate", 48).geometry.equator_radius
    for gauge in (EQUAL, DEFAULT):
        (r,) = _antisymmetric_changes("sliding", 48, gauge, ("oblate",))["oblate"]
        assert r == pytest.approx(r_free, abs=1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("model", ring_models.MODELS)
def test_both_gauges_locate_the_same_stability_changes_at_n120(model):
    """At N = 120 the antisymmetric stability changes of both first passes on equal
    chords and on the adaptive gauge: within 1e-5 where they converge fast (the sliding
    ring's, at the force-free radii: 5.6e-7 and 5.2e-7 apart; the area model's oblate:
    6.3e-7), and within the discretisation error (below the change from N = 60 to 120
    on equal chords) where a tied ring holds a large force: the pinned and area prolate
    (6.6e-5 and 4.3e-5 apart, against changes of 2.2e-4 and 6.3e-4) and the pinned oblate
    (1.2e-5 against 4.7e-5).  Those converge at first order on both gauges (pinned
    prolate, equal chords, N = 30..240: differences 5.5e-4, 2.2e-4, 1.1e-4): under a
    ring force the antisymmetric mode has a jump of its curvature at the ring (at
    r = 1.1 on the prolate the one-sided second derivative of its normal displacement
    tends to about ±2 for pinned, ±1.1 area, ±1.8 sliding, N = 60 to 240), which the
    centred stencils across node N/2 resolve at first order; the jump goes with the
    force, so the changes at small force converge fast (docs/ring.md)."""
    equal = _antisymmetric_changes(model, 120, EQUAL)
    adaptive = _antisymmetric_changes(model, 120, DEFAULT)
    coarse = _antisymmetric_changes(model, 60, EQUAL)
    fast_cases = {("sliding", "prolate"), ("sliding", "oblate"), ("area", "oblate")}
    for init in ring.BRANCHES:
        assert len(equal[init]) == len(adaptive[init]) == len(coarse[init]) >= 1
        for a, b, c in zip(equal[init], adaptive[init], coarse[init]):
            if (model, init) in fast_cases:
                assert abs(a - b) < 1e-5
            else:
                assert abs(a - b) < abs(a - c)


# ------------------------------------------------------------------ the tie's derivative
def _tied_state(n: int, model: str, gauge):
    """An asymmetric contour (not a steady state: the tie's derivative is a function of
    any state) on unevenly spaced nodes, with a grading a and a tie multiplier μ ≠ 0."""
    from vesicle.solvers.integrators import FastSystem

    theta = np.linspace(0.0, math.pi, n + 1)
    theta = theta + 0.05 * np.sin(2.0 * theta)
    rho = 0.8 * np.sin(theta) * (1.0 + 0.1 * np.cos(theta))
    z = -1.3 * np.cos(theta) + 0.05 * np.sin(theta) ** 2
    sysm = FastSystem(Problem(v=0.8, ring=0.8, ring_model=model, gauge=gauge), n)
    lam = dict.fromkeys(sysm.lay.names, 0.1)
    lam[ring_models.SHIFT], lam[ring_models.SLIP] = 0.07, 0.3
    return sysm.ring, sysm.lay.pack(rho, z, lam)


def _tie_by_differences(rows, y: np.ndarray, h: float) -> np.ndarray:
    """μ × the derivative of the tie (c_n, P_τ) by central differences of the whole tie,
    one tie per difference, with the slip row's local part (the definition that
    :meth:`vesicle.model.ring_models.RingRows.tie_derivative` computes by its solve)."""
    lay = rows.lay
    mu = y[lay.off_lam + lay.names.index(ring_models.SLIP)]
    row = lay.n_local + lay.names.index(ring_models.SLIP)
    out = np.zeros((lay.size, lay.size))
    for k in [*range(lay.off_lam), lay.off_lam + lay.names.index(ring_models.SHIFT)]:
        parts = []
        for sign in (1.0, -1.0):
            yk = y.copy()
            yk[k] += sign * h
            rho, z, _, _ = lay.unpack(yk)
            parts.append(rows.tie(yk, Geometry(rho, z)))
        out[: lay.n + 1, k] = -mu * (parts[0][0] - parts[1][0]) / (2.0 * h)
        out[row, k] = -mu * (parts[0][1] - parts[1][1]) / (2.0 * h)
    rho, z, _, _ = lay.unpack(y)
    local = rows._local_slip_gradient(Geometry(rho, z))
    out[row, : local.size] += mu * local
    return out


@pytest.mark.parametrize("model", ["pinned", "area"])
def test_the_tie_s_derivative_is_its_limit_of_differences(model):
    """On equal chords the tie's derivative (implicit differentiation of its linear
    system, exact gradients) is the limit of central differences of the whole tie: their
    distance to it falls as h² (truncation) at N = 16, 32 and 64, to 1e-5 of its size
    at h = 1e-4 of the shortest chord."""
    for n in (16, 32, 64):
        rows, y = _tied_state(n, model, EQUAL)
        rho, z, _, _ = rows.lay.unpack(y)
        chord = float(np.min(Geometry(rho, z).chords))
        exact = rows.tie_derivative(y, 1e-6 * chord)
        scale = float(np.max(np.abs(exact)))
        assert scale > 0.1
        err = [
            float(np.max(np.abs(_tie_by_differences(rows, y, h * chord) - exact))) / scale
            for h in (1e-3, 1e-4)
        ]
        assert err[1] < 1e-5, (n, err)
        assert 50.0 < err[0] / err[1] < 200.0, (n, err)  # second order in h


def test_the_tie_s_derivative_on_the_adaptive_gauge():
    """On the adaptive gauge the gauge's Jacobian is itself differenced: the derivative
    agrees with central differences of the whole tie to the nested differences' error."""
    for n in (16, 32):
        rows, y = _tied_state(n, "pinned", DEFAULT)
        rho, z, _, _ = rows.lay.unpack(y)
        exact = rows.tie_derivative(y, 1e-6 * float(np.min(Geometry(rho, z).chords)))
        ref = _tie_by_differences(rows, y, 1e-4)
        assert float(np.max(np.abs(ref - exact))) < 1e-3 * float(np.max(np.abs(exact)))

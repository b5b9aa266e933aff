"""Mirror-asymmetric ring states: the measures of where the ring sits (exact on a sphere),
the states reached off the symmetry (each on its model's parallel, below the symmetric
states, stable by the second variation and by the dynamics alike) and the branches
switched onto at the antisymmetric branch points."""

import json
import math

import numpy as np
import pytest

from vesicle import cli
from vesicle.filaments import ring
from vesicle.filaments.ring import asymmetric as ring_asymmetric
from vesicle.model import ring_models
from vesicle.model.datasets import write_netcdf
from vesicle.model.dynamics import Problem
from vesicle.model.geometry import Geometry
from vesicle.solvers.second_variation import second_variation
from vesicle.solvers.sectors import linear_stability

V = 0.7
N = 40


def _graded_sphere(n: int, a: float):
    w = 1.0 / ring_models.grading(n, a)
    theta = np.concatenate(([0.0], np.cumsum(w))) * math.pi / np.sum(w)
    return Geometry(np.sin(theta), -np.cos(theta)), float(theta[n // 2])


def test_measures_are_the_sphere_s_at_fourth_order():
    """On the unit sphere with the ring's node at polar angle θ: area below over the
    whole (1 − cos θ)/2, centroid cos θ above the ring's plane, arclength fraction θ/π."""
    errors = []
    for n in (24, 48, 96):
        geo, theta = _graded_sphere(n, 0.25)
        m = ring.measures(geo)
        exact = ((1 - math.cos(theta)) / 2, math.cos(theta), theta / math.pi)
        got = (m["area_fraction_below"], m["centroid_height"], m["ring_arclength_fraction"])
        errors.append([abs(g - e) for g, e in zip(got, exact)])
    errors = np.array(errors)
    orders = np.log2(errors[1] / errors[2])
    assert np.all(orders > 3.5), (errors, orders)
    assert np.all(errors[-1] < 1e-5)
    sym = ring.measures(_graded_sphere(48, 0.0)[0])
    assert sym["area_fraction_below"] == pytest.approx(0.5, abs=1e-13)
    assert sym["centroid_height"] == pytest.approx(0.0, abs=1e-13)
    assert sym["asymmetry"] < 1e-13


def _reached(models):
    """The lowest asymmetric state at r = 1 of each model (N = 40)."""
    return {
        model: ring.relax_asymmetric(Problem(v=V, ring=1.0, ring_model=model), N)
        for model in models
    }


@pytest.fixture(scope="module")
def reached():
    return _reached(("area",))


@pytest.mark.slow
def test_every_model_s_state_sits_on_its_parallel_and_is_stable():
    states = _reached(ring_models.MODELS)
    test_each_model_s_state_sits_on_its_parallel(states)
    test_the_reached_state_is_below_the_symmetric_ones_and_stable(states)


def test_each_model_s_state_sits_on_its_parallel(reached):
    """Off the symmetry the ring holds mid-arclength (pinned), half the area (area) or a
    parallel where the meridian is vertical (sliding): the position rows hold to round-off
    and the fourth-order measures agree with them to the polygon's O(Δs²)."""
    for model, (res, starts) in reached.items():
        assert res.converged, starts
        geo = res.geometry
        m = ring.measures(geo)
        assert m["asymmetry"] > 0.05
        assert abs(float(ring_models.position(geo, model)[0])) < 1e-9
        if model == "pinned":
            assert m["ring_arclength_fraction"] == pytest.approx(0.5, abs=5e-3)
        elif model == "area":
            assert m["area_fraction_below"] == pytest.approx(0.5, abs=5e-3)
        else:
            assert abs(float(ring_models.ring_tangent(geo))) < 1e-9
        assert geo.rho[N // 2] == pytest.approx(1.0, abs=1e-10)


def test_the_reached_state_is_below_the_symmetric_ones_and_stable(reached):
    """The state reached is lower than both symmetric states it was kicked from, and its
    stability is the same from the second variation and from the dynamics (whose pencil
    carries the tie's own derivative off the symmetry): the same signs, the rates equal
    to the discretisation of the tension's and pressure's fields (σH and 1 against the
    exact gradients of the discrete area and volume, which every mode of a state without
    symmetry feels: up to 1e-2 at N = 40, 2e-3 at N = 80, as in the symmetric sector of
    a symmetric state)."""
    for res, starts in reached.values():
        for start in starts:
            assert res.energy <= start["symmetric_energy"] + 1e-12
        sv = second_variation(res, sectors=False)
        st = linear_stability(res)
        assert st.parity[0] == 0  # no mirror symmetry to split by
        assert sv.stationarity < 1e-6
        np.testing.assert_allclose(sv.rates[:3], st.rates[:3], rtol=1.5e-2)
        assert np.sum(sv.rates > 0) == np.sum(st.rates > 0)
        assert sv.stable == st.stable


def test_the_command_line_prints_the_asymmetric_state(capsys):
    argv = ["relax", "--v", "0.7", "--ring", "1.0", "--init", "asymmetric", "--n", "32"]
    assert cli.main([*argv, "--ring-model", "area", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("energy", "force", "area_fraction_below", "centroid_height"):
        assert math.isfinite(out[key])
    assert 0.0 < out["ring_arclength_fraction"] < 1.0
    assert out["ring_model"] == "area" and out["init"] == "asymmetric"
    assert {s["from"] for s in out["starts"]} == {"prolate", "oblate"}
    assert cli.main([*argv, "--method", "explicit"]) == 2


def test_a_branch_leaves_its_branch_point(tmp_path):
    """The asymmetric branch starts at the located antisymmetric branch point of the
    symmetric branch (its first state, kind branch_point, is that symmetric state), where
    the asymmetry is zero and grows along it; the branch file says what it holds and is
    written as netCDF."""
    from vesicle.filaments import branch_file
    from vesicle.filaments.ring import branches as ring_branches

    branches = ring_branches.compute(V, n=N, model="area", inits=("prolate",))
    ds = ring.asymmetric_branches(
        V, "prolate", N, ring_model="area", branches=branches, max_points=12
    )
    desc = json.loads(ds.attrs["asymmetric_branches"])
    assert [d["from"] for d in desc] == ["prolate"]
    r_bp = desc[0]["branch_point_r"]
    stored = ring_asymmetric._branch_points(branches, "prolate")
    assert r_bp == pytest.approx(stored[0][0], abs=1e-12)
    idx = branch_file.select(ds, ring_asymmetric.SOURCE)
    assert idx.size == ds.sizes["point"]
    kinds = ds["kind"].values[idx].astype(str)
    assert kinds[0] == "branch_point"
    start = ds.isel(point=int(idx[0]))
    assert float(start["r"]) == r_bp and float(start["asymmetry"]) < 1e-12
    assert float(start["area_fraction_below"]) == pytest.approx(0.5, abs=1e-12)
    steps = idx[kinds == "step"]
    assert float(ds["r"].values[steps[0]]) == pytest.approx(r_bp, abs=2e-3)
    asym = ds["asymmetry"].values[steps]
    assert asym[0] < asym[-1] and asym[-1] > 10 * asym[0]
    assert np.all(np.isfinite(ds["energy"].values[idx]))
    assert np.all(ds["parent_branch"].values[idx] == ring.branch_code("prolate"))
    assert np.all(ds["branch_point_r"].values[idx] == r_bp)
    for name in ("energy", "area_fraction_below", "growth_rate", "r", "branch_point_r"):
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    assert ds.attrs["ring_model"] == "area" and int(ds.attrs["N"]) == N
    points = ring.asymmetric_points(ds)
    assert points[0]["branch_point_r"] == pytest.approx(r_bp)
    assert points[0]["points"] == steps.size
    write_netcdf(ds, tmp_path / "asym.nc")
    assert ring.BRANCHES == ("prolate", "oblate")


def test_the_branch_file_holds_the_asymmetric_branches(tmp_path, monkeypatch):
    """ring_branches.compute(asymmetric=True) adds, as the source ``asymmetric``, the
    branch leaving each located antisymmetric branch point (a few points of it here): its
    states say which branch and branch point they leave, the special points read from
    the file give them per symmetric branch, and the symmetric sources are unchanged."""
    import xarray as xr

    from vesicle.filaments import branch_file, special_points
    from vesicle.filaments.ring import branches as ring_branches

    monkeypatch.setattr(ring_asymmetric, "MAX_POINTS", 6)
    ds = ring_branches.compute(V, n=24, model="area", inits=("oblate",), asymmetric=True)
    write_netcdf(ds, tmp_path / "ring.nc")
    with xr.open_dataset(tmp_path / "ring.nc") as f:
        ds = f.load()
    assert set(ds["source"].values.astype(str)) == {"oblate", ring_asymmetric.SOURCE}
    pts = special_points.ring_points(ds)
    anti = [c["r"] for c in pts["stability_changes"]["oblate"] if c["sector"] == "antisymmetric"]
    branches = pts["asymmetric"]["oblate"]
    assert [b["branch_point_r"] for b in branches] == anti and anti
    idx = branch_file.select(ds, ring_asymmetric.SOURCE)
    assert np.all(ds["parent_branch"].values[idx] == ring.branch_code("oblate"))
    assert set(ds["branch_point_r"].values[idx]) == set(anti)
    assert np.all(ds["asymmetric_branch"].values[idx] >= 0)
    sym = branch_file.select(ds, "oblate")
    assert np.all(ds["asymmetric_branch"].values[sym] == -1)
    assert np.all(np.isnan(ds["area_fraction_below"].values[sym]))
    assert ds.attrs["ring_model"] == "area"


@pytest.mark.slow
def test_boundaries_add_the_asymmetric_branches(capsys):
    """``vesicle boundaries ring --json`` keeps ``stability_changes`` and adds, per
    branch, the asymmetric branches switched onto at its antisymmetric branch points."""
    argv = ["boundaries", "ring", "--v", "0.7", "--n", "40", "--ring-model", "area", "--json"]
    assert cli.main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["ring_model"] == "area"
    for init in ("prolate", "oblate"):
        anti = [c for c in out["stability_changes"][init] if c["sector"] == "antisymmetric"]
        branches = out["asymmetric"][init]
        assert [b["branch_point_r"] for b in branches] == [c["r"] for c in anti]
        for b in branches:
            assert b["points"] > 10 and b["special_points"]


@pytest.fixture(scope="module")
def from_the_oblate():
    """v = 0.8, r = 1, pinned, N = 24: the oblate is antisymmetrically unstable, the
    prolate stable; the state the oblate relaxes to is far from both."""
    return ring.relax_asymmetric(Problem(v=0.8, ring=1.0), 24)


def test_both_starts_relax_to_a_steady_state(from_the_oblate):
    """Each start reaches a steady state (the pseudo-transient phase starts at the
    time-accurate step and is given the steps to grow it), the oblate's an asymmetric one
    below the stable prolate and stable by its second variation."""
    res, starts = from_the_oblate
    assert [s["status"] for s in starts] == ["converged", "converged"], starts
    prolate, oblate = starts
    assert prolate["asymmetry"] < 1e-9  # the prolate is stable: it returns
    assert oblate["asymmetry"] > 0.1
    assert oblate["energy"] < prolate["energy"] - 0.1
    assert res.energy == oblate["energy"]
    assert second_variation(res, sectors=False).growth_rate < 0.0


@pytest.mark.slow
def test_the_explicit_scheme_reaches_the_same_asymmetric_state(from_the_oblate):
    """The paper's explicit scheme (Eq. 10 keeps the ring's node at mid-arclength; no
    symmetry imposed) from the unstable oblate lands on the state the fast solver's
    relaxation reaches: energy to 1e-4 (the two discretisations of the equal chords),
    the same side and amount of asymmetry (≈ 2 min)."""
    res, _ = from_the_oblate
    ex = ring.relax_ring(Problem(v=0.8, ring=1.0), init="oblate", n=24, method="explicit")
    assert ex.converged
    assert ex.energy == pytest.approx(res.energy, rel=1e-4)
    m, mx = ring.measures(res.geometry), ring.measures(ex.geometry)
    if (m["area_fraction_below"] - 0.5) * (mx["area_fraction_below"] - 0.5) < 0:
        mx["area_fraction_below"] = 1.0 - mx["area_fraction_below"]  # the mirror image
    assert mx["area_fraction_below"] == pytest.approx(m["area_fraction_below"], abs=2e-3)
    assert mx["asymmetry"] == pytest.approx(m["asymmetry"], rel=2e-2)


def test_the_symmetric_state_next_to_a_fold():
    """symmetric_state solves at r within 1e-8 of a fold, where Newton's method at fixed r
    from the stored neighbours fails, on the side of the fold asked for: from the fold's
    parabola, the two states at r_f − δ are ~√δ apart, each on its own segment's side."""
    from vesicle.filaments import branch_file
    from vesicle.filaments.ring import branches as ring_branches

    ds = ring_branches.compute(V, n=24, inits=("prolate",))
    folds = branch_file.select(ds, "prolate", "fold")
    i_f = int(folds[np.argmin(np.abs(ds["segment"].values[folds]))])
    r_f = float(ds["r"].values[i_f])
    rho_f = ds["rho"].values[i_f]
    steps = branch_file.select(ds, "prolate", "step")
    steps = steps[np.abs(ds["r"].values[steps] - r_f) > 1e-10]  # not the fold's own step
    seg = ds["segment"].values[steps]
    for delta in (1e-6, 1e-8):
        r = r_f - delta
        states = [ring.symmetric_state(ds, "prolate", r, segment=k) for k in (0, 1)]
        assert all(s is not None and s.problem.ring == r for s in states)
        gap = float(np.max(np.abs(states[0].contour.rho - states[1].contour.rho)))
        assert 0.1 * math.sqrt(delta) < gap < 100 * math.sqrt(delta)
        for k in (0, 1):
            assert float(np.max(np.abs(states[k].contour.rho - rho_f))) < gap
            # the stored step of segment k next to the fold is nearer the state of segment k
            near = steps[seg == k][np.argmin(np.abs(ds["r"].values[steps[seg == k]] - r_f))]
            d = [float(np.max(np.abs(x.contour.rho - ds["rho"].values[near]))) for x in states]
            assert d[k] < d[1 - k]


@pytest.mark.slow
def test_an_asymmetric_branch_joins_two_branch_points():
    """At v = 0.8 (pinned, N = 24; 60 s) the asymmetric branch leaving the prolate ends
    where it comes back to the symmetric states, at the oblate's branch point, and the
    one leaving the oblate at the prolate's: one branch joins the two (it would otherwise
    go round its closed loop, the two mirror halves, to the step budget)."""
    from vesicle.filaments import special_points
    from vesicle.filaments.ring import branches as ring_branches

    ds = ring_branches.compute(0.8, n=24, asymmetric=True)
    pts = special_points.ring_points(ds)
    bp = {
        init: [c["r"] for c in pts["stability_changes"][init] if c["sector"] == "antisymmetric"]
        for init in ring.BRANCHES
    }
    assert len(bp["prolate"]) == len(bp["oblate"]) == 1
    for init, other in (("prolate", "oblate"), ("oblate", "prolate")):
        (branch,) = pts["asymmetric"][init]
        assert branch["end_status"] == "stopped"
        end = branch["special_points"][-1]
        assert (end["kind"], end["name"]) == ("zero", "symmetric")
        assert end["r"] == pytest.approx(bp[other][0], abs=1e-3)


@pytest.mark.parametrize("model", ring_models.MODELS)
def test_every_antisymmetric_branch_point_starts_a_followed_branch(model):
    """At v = 0.7, N = 24, each located antisymmetric branch point of the prolate and of
    the oblate switches onto an asymmetric branch, followed in r with its stability (a
    second variation at every point), the asymmetry growing from zero.  A sliding ring's
    branch points are its force-free states (where its position has no stiffness: within
    5e-4 in r of the force-free equator radius at N = 24, 2e-5 at N = 48), and the branch
    that leaves one is the force-free shape with the ring off the equator: F = 0 and the
    force-free energy to discretisation error."""
    from vesicle.filaments.ring import branches as ring_branches

    ds = ring_branches.compute(V, n=24, model=model)
    for init in ring.BRANCHES:
        points = ring_asymmetric._branch_points(ds, init)
        assert points, init
        rows, info = ring_asymmetric.asymmetric_rows(ds, init, max_points=6)
        assert len(info) == len(points)
        for desc in info:
            assert desc["end_status"] != "start_failed", desc
            mine = [r for r in rows if r.ints["asymmetric_branch"] == desc["index"]]
            steps = [r for r in mine if r.kind == "step"]
            assert len(steps) >= 4
            asym = [r.scalars["asymmetry"] for r in steps]
            assert 0.0 < asym[0] < asym[-1]
            assert all(math.isfinite(r.scalars["growth_rate"]) for r in steps)
            assert all(r.ints["stable"] in (0, 1) for r in steps)
            if model == "sliding":
                r0 = float(ds.attrs[f"{init}_free_equator_radius"])
                assert abs(desc["branch_point_r"] - r0) < 5e-4
                e_free = float(ds.attrs[f"{init}_free_energy"])
                assert max(abs(r.scalars["force"]) for r in steps) < 1e-8
                assert max(abs(r.scalars["energy"] - e_free) for r in steps) < 1e-3

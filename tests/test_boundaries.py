"""The ring's branches followed through their folds, and the boundaries located on them,
checked against independent computations: natural-parameter continuation (stepping r and
halving, which ends at a fold), the crossing of energies from a grid of solves, and the
linear stability of states solved on their own."""

import json

import numpy as np
import pytest

from vesicle import cli
from vesicle.filaments import ring, special_points
from vesicle.filaments.branch_file import select
from vesicle.filaments.ring import branches as ring_branches
from vesicle.model.datasets import status_code
from vesicle.model.dynamics import Problem
from vesicle.solvers.integrators import fast

N = 40
V = 0.7

#: the smallest step of the natural continuation (the old ring_branch's)
H_MIN = 2.5e-4


@pytest.fixture(scope="module")
def branches():
    """The ring's branch file at v = 0.7, N = 40: both whole branches."""
    return ring_branches.compute(V, n=N)


@pytest.fixture(scope="module")
def found(branches):
    return special_points.ring_points(branches)


def _steps(ds, init):
    """The steps of one branch in the order of the arclength (the force-free shape
    included)."""
    return ds.isel(point=select(ds, init, ("free", "step", "bound")))


def _natural_end(init: str, r: float, h: float) -> tuple[float, float]:
    """The last r reached by natural-parameter continuation from r: fixed-r Newton solves
    from the previous state, a step refused (and halved, down to H_MIN) if the solve
    does not converge, lands on the other shape or jumps; returns (r, last step)."""
    res = ring.relax_ring(Problem(v=V, ring=r), init, n=N)
    while abs(h) >= H_MIN:
        trial = fast(
            Problem(v=V, ring=r + h),
            res.contour,
            multipliers=res.multipliers,
            dt0=1e3,
            max_steps=60,
        )
        c, c0 = trial.contour, res.contour
        jump = np.max(np.hypot(c.rho - c0.rho, c.z - c0.z))
        if trial.converged and ring.shape_class(trial.geometry) == init and jump <= 0.05:
            r, res = r + h, trial
        else:
            h *= 0.5
    return r, abs(h)


def test_fold_agrees_with_the_end_of_natural_continuation(found):
    """Natural continuation cannot pass a fold: it ends just before it, within the last
    step it failed to take (twice the last halved step)."""
    for init, start, h, fold in (
        ("prolate", 1.15, 0.01, found["prolate_fold"]),
        ("oblate", 0.62, -0.01, found["oblate_fold"]),
    ):
        end, step = _natural_end(init, start, h)
        assert 0.0 < (fold - end) * np.sign(h) <= 2 * step, (init, fold, end, step)


def test_the_grid_ends_at_the_located_fold(found):
    """On a grid the first pass reaches every radius up to the located fold and none past
    it (branch_lost, the fold named)."""
    rs = np.round(np.arange(0.5, 1.301, 0.05), 10)
    for init, fold, side in (
        ("prolate", found["prolate_fold"], 1),
        ("oblate", found["oblate_fold"], -1),
    ):
        grid = ring_branches.on_grid(V, rs, init=init, n=N)
        past = (rs - fold) * side > 0
        codes = grid["status"].values
        assert np.all(codes[~past] == status_code("converged"))
        assert np.all(codes[past] == status_code("branch_lost"))
        notes = json.loads(grid.attrs["point_messages"])
        assert all("fold" in notes[f"{r:.10g}"] for r in rs[past])


def test_r_c_agrees_with_the_crossing_on_a_fine_grid(found):
    """r_c by root finding on the two branches against the crossing of the energies
    interpolated linearly between the grid states of step 0.01."""
    step = 0.01
    rs = np.round(np.arange(0.90, 1.041, step), 10)
    e = {
        init: ring_branches.on_grid(V, rs, init=init, n=N)["energy"].values
        for init in ring.BRANCHES
    }
    r_grid = special_points.sign_change(rs, e["prolate"] - e["oblate"], rising=True)
    assert found["r_c"] == pytest.approx(r_grid, abs=step)
    assert found["r_c"] == pytest.approx(0.96, abs=0.01)  # the paper's
    # the energies of independent solves at r_c agree
    e_p = ring.relax_ring(Problem(v=V, ring=found["r_c"]), "prolate", n=N).energy
    e_o = ring.relax_ring(Problem(v=V, ring=found["r_c"]), "oblate", n=N).energy
    assert e_p == pytest.approx(e_o, abs=1e-8)


def test_past_the_fold_the_branch_is_unstable_to_a_symmetric_mode(branches, found):
    """The first pass is stable to mirror-symmetric modes; past the first fold (the part
    that turns back) the largest symmetric growth rate is positive."""
    for init, segment in (("prolate", 1), ("oblate", -1)):
        ds = _steps(branches, init)
        seg = ds["segment"].values
        mu = ds["growth_rate_symmetric"].values
        assert np.all(mu[seg == 0] < 0.0)
        past = seg == segment
        assert past.sum() >= 5
        assert np.all(mu[past] > 0.0)
        assert np.all(ds["stable_symmetric"].values[past] == 0)
    # the prolate turns back toward smaller r past its fold
    ds = _steps(branches, "prolate")
    r = ds["r"].values
    past = ds["segment"].values == 1
    assert r[past].max() < found["prolate_fold"] and r[past].min() < 1.0


def test_the_first_pass_is_the_state_of_an_independent_solve():
    """The grid states of the first pass equal those relax_ring reaches on its own path
    to each radius (energy to 1e-9)."""
    rs = np.array([0.3, 0.6, 0.9, 1.1])
    grid = ring_branches.on_grid(V, rs, init="prolate", n=N)
    for r, e in zip(rs, grid["energy"].values, strict=True):
        res = ring.relax_ring(Problem(v=V, ring=float(r)), "prolate", n=N)
        assert res.converged
        assert res.energy == pytest.approx(e, abs=1e-9)


def test_located_points_are_sign_changes_of_independent_solves(found):
    """Each located point is where the quantity changes sign, to 1e-5 in r: the ring force
    at the prolate's energy maximum, the antisymmetric growth rate where the prolate
    (above) and the oblate (below) lose stability."""
    d = 1e-5
    r = found["prolate_force_zero"]
    f = [
        ring.analyse(ring.relax_ring(Problem(v=V, ring=x), "prolate", n=N))["force"]
        for x in (r - d, r + d)
    ]
    assert f[0] > 0 > f[1]
    changes = found["stability_changes"]
    for init, unstable in (("prolate", "above"), ("oblate", "below")):
        (anti,) = [c for c in changes[init] if c["sector"] == "antisymmetric"]
        assert anti["unstable"] == unstable and anti["segment"] == 0
        mu = [
            ring.linear_stability(
                ring.relax_ring(Problem(v=V, ring=x), init, n=N)
            ).growth_rate_antisymmetric
            for x in (anti["r"] - d, anti["r"] + d)
        ]
        assert (mu[0] < 0 < mu[1]) if unstable == "above" else (mu[0] > 0 > mu[1])
    # the symmetric sector changes stability at the folds
    for init, fold in (("prolate", found["prolate_fold"]), ("oblate", found["oblate_fold"])):
        (sym,) = [c for c in changes[init] if c["sector"] == "symmetric"]
        assert sym["r"] == pytest.approx(fold, abs=1e-6)
        assert sym["unstable"] == "past the fold"


def test_known_boundaries_at_v07(found):
    """The values of docs/ring.md, at N = 40 within the discretisation error."""
    assert found["prolate_fold"] == pytest.approx(1.1837, abs=1e-3)
    assert found["prolate_force_zero"] == pytest.approx(1.1373, abs=1e-3)
    assert found["oblate_fold"] == pytest.approx(0.5714, abs=1e-3)
    assert found["oblate_end_reason"] == "fold"
    assert found["oblate_force_zero"] == pytest.approx(0.7166, abs=1e-3)


def test_the_oblate_ends_by_pole_contact_at_low_v():
    """At v = 0.6 the oblate's lower side ends where its poles meet, not at a fold."""
    ds = ring_branches.compute(0.6, n=N, inits=("oblate",))
    out = special_points.ring_branch_points(ds, "oblate")
    assert out["lower_fold"] is None
    assert out["lower_end_reason"].startswith("pole contact")
    assert float(_steps(ds, "oblate")["pole_distance"].values[0]) < 1e-3


def test_the_branch_file_is_self_describing(branches):
    for name in list(branches.data_vars) + list(branches.coords):
        attrs = branches[name].attrs
        assert "units" in attrs and "long_name" in attrs, name
    for key in ("N", "v", "prolate_upper_end_r", "oblate_lower_end_reason", "git_commit"):
        assert key in branches.attrs
    assert branches["rho"].dims == ("point", "s")
    for init in ring.BRANCHES:
        assert np.all(np.diff(_steps(branches, init)["arclength"].values) > 0)
    kinds = set(branches["kind"].values.astype(str).tolist())
    assert {"free", "step", "fold", "zero", "crossing"} <= kinds


def test_cli_prints_the_keys(capsys):
    code = cli.main(["boundaries", "ring", "--v", "0.7", "--n", "40", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    for key in (
        "r_c",
        "prolate_fold",
        "prolate_force_zero",
        "oblate_fold",
        "oblate_end",
        "oblate_end_reason",
        "stability_changes",
    ):
        assert key in out, key
    assert set(out["stability_changes"]) == {"prolate", "oblate"}
    code = cli.main(["branch", "ring", "--v", "0.7", "--init", "oblate", "--n", "40", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("special_points", "lower_fold", "lower_end_reason", "stability_changes"):
        assert key in out, key
    assert any(p["kind"] == "fold" for p in out["special_points"])


def test_cli_refuses_bad_flags(capsys):
    assert cli.main(["boundaries", "ring", "--v", "1.5", "--n", "40"]) == 2
    assert "--v" in capsys.readouterr().err
    assert cli.main(["branch", "ring", "--v", "0.7", "--n", "41"]) == 2
    assert "--n" in capsys.readouterr().err


def test_grid_points_past_the_fold_are_not_the_branch():
    """Radii past the fold are reported as branch_lost with no state, never as the
    branch."""
    ds = ring_branches.on_grid(V, [1.1, 1.18, 1.2, 1.25], init="prolate", n=N)
    codes = ds["status"].values
    assert codes[0] == codes[1] == status_code("converged")
    assert codes[2] == codes[3] == status_code("branch_lost")
    assert np.isnan(ds["energy"].values[2:]).all()

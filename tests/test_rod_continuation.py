"""The rod's whole branches by continuation in ℓ: the located boundaries, the branch point
against the two separate starts, the stability of free shapes, and the command line."""

import json
import math

import numpy as np
import pytest

from vesicle.cli import main
from vesicle.filaments.rod import branches as rod_branches
from vesicle.model.dynamics import Problem
from vesicle.model.gauge import POINT_LOAD
from vesicle.model.shapes import initial_shape
from vesicle.solvers.integrators import fast

V = 0.7
N = 40

#: the public keys of ``vesicle boundaries rod --json``
KEYS = (
    "ell_free",
    "ell_protrusion",
    "ell_branch_point",
    "ell_energy_crossing",
    "ell_metastable_end",
)


@pytest.fixture(scope="module")
def boundaries():
    """``vesicle boundaries rod --v 0.7 --n 40 --json``, parsed."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["boundaries", "rod", "--v", str(V), "--n", str(N), "--json"]) == 0
    return json.loads(buf.getvalue())


def test_boundaries_json_keys_and_types(boundaries):
    for key in (*KEYS, "ell_protrusion_criterion", "branch_point_type", "stability_changes"):
        assert key in boundaries, key
    for key in KEYS:
        assert boundaries[key] is None or isinstance(boundaries[key], float), key
    assert boundaries["family"] == "rod" and boundaries["N"] == N
    assert boundaries["branch_point_type"] in ("subcritical", "supercritical")
    # the order of the boundaries along ℓ
    assert boundaries["ell_free"] < boundaries["ell_protrusion"] < 5.0
    assert boundaries["ell_free"] < boundaries["ell_branch_point"] < 5.0


def test_ell_free_is_the_free_prolate_pole_distance(boundaries):
    """The force zero located on the branch (the run starts with the rod pulling) is the
    pole distance of the free prolate, relaxed here without any rod."""
    problem = Problem(mode="area_volume", v=V, gauge=POINT_LOAD)
    free = fast(problem, initial_shape("prolate", N, V), tol=1e-10)
    assert free.converged
    assert boundaries["ell_free"] == pytest.approx(free.geometry.pole_distance, abs=1e-6)


def test_branch_point_matches_the_two_separate_starts(boundaries):
    """Where the one-tube branch from a seeded start (computed without the switch) first
    has the lower energy, the symmetric branch's located branch point lies within one grid
    step."""
    step = 0.05
    ells = np.round(np.arange(4.4, 4.85, step), 10)
    ds = rod_branches.compute(V, n=N, targets=ells, one_tube=False)
    b = rod_branches.grid(ds, ells)
    sym, asym = b["symmetric"], b["asymmetric"]
    lower = (asym["one_tube_branch"].values == 1) & (
        asym["energy"].values < sym["energy"].values - 1e-9
    )
    assert lower.any() and not lower[0]
    first = float(ells[np.argmax(lower)])
    assert first - step - 1e-9 <= boundaries["ell_branch_point"] <= first + 1e-9
    # the symmetric shape is unstable to an antisymmetric mode past the branch point
    g = sym["growth_rate_antisymmetric"].values
    past = ells > boundaries["ell_branch_point"] + 1e-3
    before = ells < boundaries["ell_branch_point"] - 1e-3
    assert np.all(g[past] > 0) and np.all(g[before] < 0)


def test_supercritical_branch_point_energy_crossing(boundaries):
    """If the one-tube branch leaves toward longer rods its energy is below the symmetric
    one from the branch point on: the crossing is the branch point."""
    if boundaries["branch_point_type"] == "supercritical":
        assert boundaries["ell_energy_crossing"] == boundaries["ell_branch_point"]
    else:
        assert boundaries["ell_metastable_end"] < boundaries["ell_energy_crossing"]


def test_free_shape_point_has_negative_growth_rates():
    ds = rod_branches.on_grid(V, [3.0, 3.5], n=N)
    assert np.all(ds["force"].values == 0.0)
    for name in ("growth_rate", "growth_rate_symmetric", "growth_rate_antisymmetric"):
        values = ds[name].values
        assert np.all(np.isfinite(values)) and np.all(values < 0.0), name
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    assert np.all(ds["stable"].values == 1)


def test_stability_of_a_pushed_symmetric_point_switches_at_the_branch_point(boundaries):
    """Just below and just above the located branch point the antisymmetric growth rate
    has opposite signs (the point is a zero, not an interpolation)."""
    ell = boundaries["ell_branch_point"]
    ds = rod_branches.on_grid(V, [ell - 0.01, ell + 0.01], n=N)
    g = ds["growth_rate_antisymmetric"].values
    assert g[0] < 0.0 < g[1]
    assert math.isfinite(ds["growth_rate_symmetric"].values[1])


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        (["boundaries", "rod", "--v", "1.5"], "--v=1.5"),
        (["boundaries", "rod", "--v", "0.7", "--n", "41"], "--n=41"),
        (["boundaries", "rod", "--v", "0.7", "--max-wall", "0"], "--max-wall=0.0"),
        (["branch", "rod", "--v", "0.7", "--init", "prolate"], "invalid --init='prolate'"),
        (["branch", "ring", "--v", "0.7", "--init", "symmetric"], "invalid --init='symmetric'"),
    ],
)
def test_bad_input_is_one_line_naming_the_flag(args, flag, capsys):
    try:
        code = main(args)
    except SystemExit as exc:  # argparse's own checks
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and flag in err, err


def test_branch_asymmetric_is_the_switched_one_tube_branch(tmp_path, capsys):
    """``vesicle branch rod --init asymmetric`` starts at the symmetric branch point and
    follows a mirror-asymmetric branch that is lower in energy than the symmetric one."""
    import xarray as xr

    out = tmp_path / "one.nc"
    args = ["branch", "rod", "--v", str(V), "--n", str(N), "--init", "asymmetric"]
    assert main([*args, "--json", "--out", str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["init"] == "asymmetric" and report["points"] > 5
    with xr.open_dataset(out) as ds:
        ell = ds["ell"].values
        assert np.all(ds["asymmetry"].values[1:] > 1e-3)
        assert ds["ell"].attrs["units"] and ds["energy"].attrs["long_name"]
        k = int(np.argmin(np.abs(ell - 4.8)))
        e_one = float(ds["energy"].values[k])
    sym = rod_branches.on_grid(V, [float(ell[k])], n=N)
    assert e_one < float(sym["energy"].values[0]) - 1e-4

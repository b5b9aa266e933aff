"""The asymmetric init of the rod's grid: the one-tube branch switched onto at the
symmetric branch point, its source, its mirror asymmetry and energy, and its agreement
with the one-tube branch from a seeded start, computed without the switch."""

import numpy as np
import pytest

from vesicle.filaments import rod
from vesicle.filaments.rod import branches as rod_branches
from vesicle.model.datasets import status_code

V = 0.7
N = 48
#: around the branch point (4.60 at N = 48-60, v = 0.7) and past it
ELLS = (4.4, 4.5, 4.8, 5.0, 5.4)
SOURCES = rod.ONE_TUBE_SOURCES
GOOD = status_code("converged")


def _grids(ells, **kw):
    ds = rod_branches.compute(V, n=N, targets=ells, **kw)
    out = rod_branches.grid(ds, ells)
    bp = rod_branches._branch_point(ds)
    out["asymmetric"].attrs["ell_branch_point"] = np.nan if bp is None else bp
    return out


@pytest.fixture(scope="module")
def switched():
    return _grids(ELLS)


@pytest.fixture(scope="module")
def seeded():
    return _grids(ELLS[2:], one_tube=False)["asymmetric"]


def test_above_the_branch_point_the_state_is_the_switched_one_tube(switched):
    sym, asym = switched["symmetric"], switched["asymmetric"]
    ell_bp = float(asym.attrs["ell_branch_point"])
    assert 4.5 < ell_bp < 4.8
    above = asym["ell"].values > ell_bp
    source = asym["one_tube_source"].values
    assert np.all(source[above] == SOURCES.index("switched_branch"))
    assert np.all(asym["status"].values == GOOD)
    assert np.all(asym["one_tube_branch"].values[above] == 1)
    assert np.all(asym["asymmetry"].values[above] > 1e-2)
    assert np.all(asym["energy"].values[above] < sym["energy"].values[above] - 1e-4)
    # the bulb at the bottom, as the seeded start has it
    assert np.all(asym["centroid_offset"].values[above] < 0.0)
    assert np.all(sym["one_tube_source"].values == 0)
    attrs = asym["one_tube_source"].attrs
    assert attrs["long_name"] and attrs["flag_meanings"].split() == list(SOURCES)


def test_below_the_branch_point_the_state_is_the_symmetric_one(switched):
    sym, asym = switched["symmetric"], switched["asymmetric"]
    below = asym["ell"].values < float(asym.attrs["ell_branch_point"])
    assert below.sum() == 2
    assert np.all(asym["one_tube_source"].values[below] == 0)
    for name in ("energy", "force", "asymmetry"):
        np.testing.assert_array_equal(asym[name].values[below], sym[name].values[below])


def test_switched_branch_agrees_with_the_seeded_start(switched, seeded):
    """Where the seeded start converges on the one tube, its energy is the switched
    branch's to 1e-8 (the same discrete equilibrium, found two ways)."""
    asym = switched["asymmetric"].sel(ell=list(ELLS[2:]))
    both = (seeded["one_tube_source"].values == SOURCES.index("seeded_start")) & (
        asym["one_tube_source"].values == SOURCES.index("switched_branch")
    )
    assert both.sum() >= 2
    np.testing.assert_allclose(
        asym["energy"].values[both], seeded["energy"].values[both], rtol=0, atol=1e-8
    )
    np.testing.assert_allclose(
        asym["asymmetry"].values[both], seeded["asymmetry"].values[both], atol=1e-6
    )


def test_rods_below_the_branch_point_keep_the_symmetric_state():
    """Rods all below the branch point: the symmetric state (a seeded start merges with
    it there), never the switched branch."""
    asym = _grids((4.0, 4.3))["asymmetric"]
    assert float(asym.attrs["ell_branch_point"]) > 4.3
    assert np.all(asym["one_tube_source"].values == 0)

"""The ring's third init (the mirror-asymmetric states) in the grid datasets, the lowest
linearly stable state of each cell, and the asymmetric branches of Fig. 3a's data."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from vesicle.filaments import branch_file
from vesicle.filaments.ring import asymmetric as ring_asymmetric
from vesicle.filaments.ring import branches as ring_branches
from vesicle.model.datasets import status_code
from vesicle.pipeline import sweep

ROOT = Path(__file__).resolve().parents[1]
_GOOD = status_code("converged")


def _synthetic(seed: int) -> xr.Dataset:
    """An assembled ring grid dataset (v, r, init) of random energies, statuses, shape
    labels and stability flags."""
    rng = np.random.default_rng(seed)
    vs, rs, inits = [0.7, 0.8, 0.9], [0.3, 0.6, 0.9, 1.2], ["prolate", "oblate", "asymmetric"]
    shape = (len(vs), len(rs), len(inits))
    statuses = [status_code(s) for s in ("converged", "branch_lost", "infeasible")]
    status = rng.choice(statuses, size=shape, p=[0.7, 0.2, 0.1]).astype(np.int8)
    status[0, 0, 1] = status_code("unresolved")
    energy = rng.uniform(1.0, 2.5, size=shape)
    stable = rng.choice([-1, 0, 1], size=shape, p=[0.1, 0.4, 0.5]).astype(np.int8)
    branch = np.empty(shape, np.int8)
    branch[..., 0] = rng.choice([0, 1], size=shape[:2], p=[0.8, 0.2])  # a prolate may be
    branch[..., 1] = rng.choice([0, 1], size=shape[:2], p=[0.2, 0.8])  # labelled oblate
    branch[..., 2] = -1
    dims = ("v", "r", "init")
    return xr.Dataset(
        {
            "status": (dims, status),
            "energy": (dims, energy),
            "stable": (dims, stable),
            "branch": (dims, branch),
        },
        coords={"v": vs, "r": rs, "init": inits},
    )


@pytest.mark.parametrize("seed", range(5))
def test_stable_min_is_the_lowest_stable_state_of_the_three(seed):
    """state_stable_min, cell by cell, against a loop over the per-init energies,
    statuses and stability flags; branch_min (Fig. 3c) stays among the symmetric states
    and energy_asymmetric is the asymmetric init's converged energy."""
    ds = sweep.derive(_synthetic(seed), "ring", {})
    code = {"prolate": 0, "oblate": 1}
    for i in range(ds.sizes["v"]):
        for j in range(ds.sizes["r"]):
            cell = ds.isel(v=i, r=j)
            st, e = cell["status"].values, cell["energy"].values
            stab, br = cell["stable"].values, cell["branch"].values
            best, best_e = -1, np.inf
            for k, init in enumerate(cell["init"].values):
                if st[k] == _GOOD and stab[k] == 1 and e[k] < best_e:
                    best_e = e[k]
                    best = 2 if init == "asymmetric" else int(br[k])
            if (st == status_code("unresolved")).any():
                best = -1
            assert int(cell["state_stable_min"]) == best, (i, j)
            sym, sym_e = -1, np.inf
            for k, init in enumerate(cell["init"].values):
                if init in code and st[k] == _GOOD and e[k] < sym_e:
                    sym, sym_e = int(br[k]), e[k]
            if (st[:2] == status_code("unresolved")).any():
                sym = -1
            assert int(cell["branch_min"]) == sym, (i, j)
            ea = float(cell["energy_asymmetric"])
            assert (ea == e[2]) if st[2] == _GOOD else np.isnan(ea)
    meanings = ds["state_stable_min"].attrs["flag_meanings"].split()
    assert meanings == ["none", "prolate", "oblate", "asymmetric"]
    assert ds["state_stable_min"].attrs["long_name"]


@pytest.fixture(scope="module")
def small_branch_file():
    """A ring branch file at N = 24 (area model, oblate only) with its asymmetric branch,
    a few points of it, solved at four radii next to its branch point."""
    mp = pytest.MonkeyPatch()
    mp.setattr(ring_asymmetric, "MAX_POINTS", 6)
    follow = ring_asymmetric._follow

    def near(sym, full, res, r_bp, lo, hi, max_points, targets=()):
        offsets = (-4e-3, -1e-3, 1e-3, 4e-3)
        return follow(sym, full, res, r_bp, lo, hi, max_points, [r_bp + d for d in offsets])

    mp.setattr(ring_asymmetric, "_follow", near)
    try:
        ds = ring_branches.compute(0.7, n=24, model="area", inits=("oblate",), asymmetric=True)
    finally:
        mp.undo()
    return ds


def test_the_asymmetric_init_reads_the_asymmetric_states_at_the_grid(small_branch_file):
    """The init ``asymmetric`` of the ring grid is, at each radius an asymmetric branch
    was solved at, its lowest state there (a mirror-asymmetric shape, r exactly the
    target) with its stability; elsewhere ``branch_lost``; and the grid dataset of the
    sweep carries it as a third init."""
    ds = small_branch_file
    idx = branch_file.select(ds, ring_asymmetric.SOURCE, "target")
    assert idx.size > 0
    solved = sorted({round(float(r), 10) for r in ds["r"].values[idx]})
    rs = [*solved, 1.2]
    g = ring_branches.grid(ds, rs, ring_branches.GRID_INITS)["asymmetric"]
    for r in solved:
        here = idx[np.abs(ds["r"].values[idx] - r) < 1e-9]
        one = g.sel(r=r)
        assert int(one["status"]) == _GOOD
        assert float(one["energy"]) == pytest.approx(ds["energy"].values[here].min(), abs=0)
        assert int(one["stable"]) in (0, 1)
        assert int(one["branch"]) == -1
        # off the mirror symmetry: the mirror image of a node is not a node of the shape
        assert ds["asymmetry"].values[here].max() > 1e-4
    assert int(g.sel(r=1.2)["status"]) == status_code("branch_lost")
    piece = sweep.grid_piece("ring", ds, rs, ["oblate", "asymmetric"])
    assert piece["init"].values.tolist() == ["oblate", "asymmetric"]
    out = sweep.derive(sweep.assemble([piece], "ring"), "ring", {})
    assert "asymmetric" in out["init"].values and "state_stable_min" in out
    assert {"energy_asymmetric", "branch_min"} <= set(out.data_vars)


def test_fig3a_data_hold_the_asymmetric_branch(small_branch_file, tmp_path):
    """Fig. 3a's data hold the asymmetric branch (its states, their stability, the branch
    point it leaves, which lies on the oblate's located antisymmetric zero) and the
    figure is drawn with it."""
    spec = importlib.util.spec_from_file_location(
        "ring_figures", ROOT / "workflow" / "scripts" / "ring_figures.py"
    )
    mod = importlib.util.module_from_spec(spec)
    sys.modules["ring_figures"] = mod
    spec.loader.exec_module(mod)
    ds = small_branch_file
    data = mod.compute(ds, [0.8, 1.0, 1.2])
    assert "asymmetric" in data["init"].values
    assert data.sizes["asymmetric_point"] > 3
    assert set(np.unique(data["asymmetric_stable"].values)) <= {-1, 0, 1}
    zeros = branch_file.select(ds, "oblate", "zero", "growth_antisymmetric")
    assert np.allclose(
        np.sort(data["asymmetric_branch_point_r"].values), np.sort(ds["r"].values[zeros])
    )
    assert list(data["asymmetric_parent"].values) == ["oblate"] * data.sizes["asymmetric_branch"]
    opts = mod.default_drawing()
    outputs = {k: str(tmp_path / f"{k}.{k[2:]}") for k in ("a_png", "a_pdf", "b_png", "b_pdf")}
    mod.draw(data, mod.full_view(ds), outputs, opts)
    assert all(Path(p).stat().st_size > 0 for p in outputs.values())

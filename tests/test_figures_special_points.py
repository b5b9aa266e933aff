"""The whole branches and located special points of Figs. 2a and 3a.

Fig. 3a: the whole branches read from the ring's branch file (``ring_figures.full_view``)
hold both sides of each branch at v = 0.7 with its folds, the unstable part past the
prolate fold (r decreasing after it); the figure draws those parts in the style of a
symmetric instability and marks the located points; the figure rule reads the branch file
of its v.  Fig. 2a: the located lengths are those of the rod's branch file of the figure's
v, drawn with the branch point's type; the figure rule reads that branch file, the one of
the sweep when the figure's v is one of the sweep's.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from conftest import load_workflow_script as _script
from vesicle.filaments import special_points
from vesicle.filaments.ring import branches as ring_branches
from vesicle.model.datasets import write_netcdf
from vesicle.pipeline import located_boundaries as boundary_curves

ROOT = Path(__file__).resolve().parents[1]

N = 32
V = 0.7
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]


# --------------------------------------------------------------------------- Fig. 3a


@pytest.fixture(scope="module")
def branches(tmp_path_factory):
    """The ring's branch file at v = 0.7, written and read back."""
    path = tmp_path_factory.mktemp("fig3a") / "branches.nc"
    write_netcdf(ring_branches.compute(V, n=N), path)
    return xr.load_dataset(path)


@pytest.fixture(scope="module")
def full(branches):
    """Its whole branches as Fig. 3a draws them."""
    return _script("ring_figures").full_view(branches)


def _branch(full, init):
    return _script("ring_figures").whole_branch(full, init)


def _folds(one):
    kinds = one["special_kind"].values
    return np.sort(one["special_r"].values[kinds == "fold"])


def test_both_sides_of_each_branch_with_their_folds(branches, full):
    assert list(full["init"].values) == ["prolate", "oblate"]
    pro, obl = _branch(full, "prolate"), _branch(full, "oblate")
    for init, one in (("prolate", pro), ("oblate", obl)):
        assert np.isfinite(one["r"].values).all()  # the padding is cut off
        a = branches["arclength"].values[
            special_points.select(branches, init, ("free", "step", "bound"))
        ]
        assert (a < 0).any() and (a > 0).any()  # both sides of the force-free shape
        assert np.all(np.diff(a) > 0)
    # the prolate folds near r = 1.18 and turns back; the oblate folds near r = 0.57
    pf = _folds(pro)
    assert pf.size >= 1 and abs(pf.max() - 1.18) < 0.03, pf
    of = _folds(obl)
    assert of.size >= 1 and abs(of.min() - 0.57) < 0.03, of
    assert set(np.unique(pro["segment"].values)) >= {0, 1}
    assert set(np.unique(obl["segment"].values)) >= {0, -1}


def test_the_unstable_part_past_the_prolate_fold_is_there(full):
    pro = _branch(full, "prolate")
    seg = pro["segment"].values
    fold = _folds(pro).max()
    past = seg == 1
    r_past = pro["r"].values[past]
    assert past.sum() >= 3
    assert np.all(np.diff(r_past) < 0)  # r decreasing after the fold
    assert r_past.max() <= fold + 1e-9 and r_past.min() < fold - 0.1
    assert (pro["stable_symmetric"].values[past] == 0).all()  # unstable, symmetric mode
    assert (pro["stable"].values[past] == 0).all()


def test_the_branch_file_says_what_it_holds(branches, full):
    for name, da in branches.variables.items():
        assert "units" in da.attrs and "long_name" in da.attrs, name
    assert np.isfinite(float(full["r_c"])) and abs(float(full["r_c"]) - 0.966) < 0.02
    located = special_points.ring_points(branches)
    assert located["prolate_fold"] == pytest.approx(_folds(_branch(full, "prolate"))[-1])
    kinds = set(_branch(full, "prolate")["special_name"].values) | set(
        _branch(full, "oblate")["special_name"].values
    )
    assert {"growth_antisymmetric", "force"} <= kinds


def test_fig3a_draws_the_whole_branches_and_every_located_point(full):
    import matplotlib.pyplot as plt

    figures = _script("ring_figures")
    assert list(figures.stability_kind([1, 0, 0, -1], [1, 1, 0, 1])) == [
        "stable",
        "antisymmetric",
        "symmetric",
        "unknown",
    ]
    fig, ax = plt.subplots()
    seen = set()
    counts = figures.draw_whole_branch(ax, _branch(full, "prolate"), "k", seen)
    assert counts.get("symmetric", 0) >= 1 and counts.get("antisymmetric", 0) >= 1, counts
    xmax = max(line.get_xdata().max() for line in ax.lines)
    assert xmax == pytest.approx(_folds(_branch(full, "prolate")).max())
    ax.clear()
    labelled = set()
    drawn = figures.draw_located(ax, _branch(full, "oblate"), "k", labelled)
    labels = {label for label, _ in drawn}
    assert any("fold" in s for s in labels)
    assert any("branch point" in s for s in labels)
    assert any("f = 0" in s for s in labels)
    plt.close(fig)


# --------------------------------------------------------------------------- Fig. 2a


def test_fig2a_marks_the_located_lengths_and_the_branch_point_type(tmp_path):
    import matplotlib.pyplot as plt

    figures = _script("rod_figures")
    names = [name for name, _ in boundary_curves.BOUNDARIES["rod"]]
    ds = xr.Dataset(
        {"located_ell": ("special_length", [3.8, 4.5, 4.6, 4.6, np.nan])},
        coords={"special_length": names},
        attrs={"branch_point_type": "supercritical"},
    )
    fig, ax = plt.subplots()
    drawn = figures.draw_located(ax, ds)
    assert drawn == names[:4]
    labels = [line.get_label() for line in ax.lines if not line.get_label().startswith("_")]
    assert any("branch point" in s and "supercritical" in s for s in labels), labels
    assert len(labels) == 4
    plt.close(fig)


# --------------------------------------------------------------------------- the DAG


def _dry_run(tmp_path, cfg, *targets):
    config = tmp_path / "c.yaml"
    config.write_text(yaml.safe_dump(cfg))
    proc = subprocess.run(
        [*SNAKEMAKE, "--directory", str(tmp_path), "-n", "-p", *targets, "--configfile", config],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


@pytest.fixture
def test_config():
    return yaml.safe_load((ROOT / ".test" / "config" / "config.yaml").read_text())


def test_fig3a_reads_the_branch_file_of_its_v(tmp_path, test_config, job_counts):
    out = _dry_run(tmp_path, test_config, "results/figures/fig3a.png")
    jobs = job_counts(out)
    assert jobs.get("ring_fig3") == 1 and jobs.get("branches") == 1, out
    n = test_config.get("ring_figures", {}).get("N") or test_config["N"]
    assert f"results/branches/ring/N{n}/v~0.7.nc" in out


def test_fig2a_reads_the_sweep_branch_file_of_its_v(tmp_path, test_config, job_counts):
    jobs = job_counts(_dry_run(tmp_path, test_config, "results/rod/fig2a.nc"))
    assert jobs.get("branches") == 1 and jobs.get("rod_fig2") == 1, jobs
    # a v of no sweep: its own branch job
    test_config["rod_figures"]["fig2"]["v"] = 0.72
    out = _dry_run(tmp_path, test_config, "results/rod/fig2a.nc")
    assert "v~0.72.nc" in out

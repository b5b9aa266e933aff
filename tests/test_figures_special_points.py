"""The whole branches and located special points of Figs. 2a and 3a.

Fig. 3a: the whole-branch dataset (``ring_figures.py full``) holds both sides of each
branch at v = 0.7 with its folds, the unstable part past the prolate fold (r decreasing
after it), units and long names; the figure draws those parts in the style of a symmetric
instability and marks the located points; the figure rule depends on the dataset.
Fig. 2a: the located lengths are read from the v row of the boundaries file (or the rule
locates them itself when its v has no row), drawn with the branch point's type; the data
rule takes ``results/rod_boundaries.nc``.
"""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

ROOT = Path(__file__).resolve().parents[1]
if importlib.util.find_spec("vesicle") is None:
    sys.path.insert(0, str(ROOT / "src"))

from conftest import load_workflow_script as _script  # noqa: E402
from vesicle import boundary_curves  # noqa: E402
from vesicle.io import write_netcdf  # noqa: E402

N = 32
V = 0.7
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]


# --------------------------------------------------------------------------- Fig. 3a


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """The whole-branch dataset of Fig. 3a at v = 0.7, written and read back."""
    figures = _script("ring_figures")
    ds = figures.compute_full({"v": V, "n": N, "tol": 1e-8, "max_wall": 120.0})
    path = tmp_path_factory.mktemp("fig3a") / "fig3a_full.nc"
    write_netcdf(ds, path)
    return xr.load_dataset(path)


def _branch(full, init):
    return _script("ring_figures").whole_branch(full, init)


def _folds(one):
    kinds = one["special_kind"].values
    return np.sort(one["special_r"].values[kinds == "fold"])


def test_both_sides_of_each_branch_with_their_folds(full):
    assert list(full["init"].values) == ["prolate", "oblate"]
    pro, obl = _branch(full, "prolate"), _branch(full, "oblate")
    for one in (pro, obl):
        assert np.isfinite(one["r"].values).all()  # the padding is cut off
        a = one["arclength"].values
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


def test_the_dataset_says_what_it_holds(full):
    for name, da in full.variables.items():
        assert "units" in da.attrs and "long_name" in da.attrs, name
    assert np.isfinite(float(full["r_c"])) and abs(float(full["r_c"]) - 0.966) < 0.02
    located = json.loads(full.attrs["boundaries"])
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


def _rod_boundaries_file(path, vs, bp_type="supercritical"):
    names = [name for name, _ in boundary_curves.BOUNDARIES["rod"]]
    rows, details = [], []
    for v in vs:
        answer = {
            "ell_free": 3.8 + v,
            "ell_protrusion": 4.5 + v,
            "ell_branch_point": 4.6 + v,
            "ell_energy_crossing": 4.6 + v,
            "ell_metastable_end": None,
            "branch_point_type": bp_type,
        }
        rows.append([np.nan if answer[k] is None else answer[k] for k in names])
        details.append(json.dumps(answer))
    k = len(vs)
    ds = boundary_curves._dataset("rod", vs, rows, [0] * k, [""] * k, details, [1.0] * k)
    ds.attrs["N"] = N
    write_netcdf(ds, path)
    return path


def test_the_located_lengths_are_the_row_of_the_figure_v(tmp_path):
    figures = _script("rod_figures")
    path = _rod_boundaries_file(tmp_path / "rod_boundaries.nc", [0.6, 0.7, 0.8])
    got = figures.located_lengths(0.7, {}, str(path))
    assert got["values"]["ell_branch_point"] == pytest.approx(5.3)
    assert got["values"]["ell_metastable_end"] is None
    assert got["details"]["branch_point_type"] == "supercritical"
    with pytest.raises(ValueError, match="not among"):
        figures.located_lengths(0.72, {}, str(path))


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


def test_fig3a_depends_on_the_whole_branches(tmp_path, test_config, job_counts):
    out = _dry_run(tmp_path, test_config, "results/figures/fig3a.png")
    jobs = job_counts(out)
    assert jobs.get("ring_fig3a_full") == 1, out
    assert jobs.get("ring_fig3_data") == 1, out
    assert "results/ring/fig3a_full.nc" in out


def test_fig2a_takes_the_located_boundaries(tmp_path, test_config, job_counts):
    jobs = job_counts(_dry_run(tmp_path, test_config, "results/rod/fig2a.nc"))
    assert jobs.get("boundaries_assemble") == 1, jobs
    assert jobs.get("boundaries_point") == len(test_config["rod"]["v"]), jobs
    # a v without a row of the boundaries: the figure's job locates them itself
    test_config["rod_figures"]["fig2"]["v"] = 0.72
    jobs = job_counts(_dry_run(tmp_path, test_config, "results/rod/fig2a.nc"))
    assert "boundaries_assemble" not in jobs and "boundaries_point" not in jobs, jobs
    assert jobs.get("rod_fig2a_data") == 1, jobs

"""The Python snippets of docs/inspect.md run as written, one after the other in one
namespace, in a folder whose ``results/`` holds small rod and ring phase datasets made by
real sweeps at low N (with the attributes the workflow's assembly adds)."""

import json
import re
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

from vesicle.model.datasets import write_netcdf
from vesicle.pipeline import sweep

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "inspect.md"
N = 24
OPTIONS = {"n": N, "tol": 1e-7, "max_wall": 120.0}


def python_blocks(text: str) -> list[str]:
    """The bodies of the ```python fenced blocks, in order."""
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def _phase_file(path: Path, family: str, vs, grid) -> None:
    ds = sweep.sweep(family, vs, grid, scheduler="synchronous", progress=False, **OPTIONS)
    config = {"N": N, family: {"v": vs, sweep.FAMILIES[family].parameter: grid}}
    ds.attrs.update(
        sweep.sweep_attrs(
            family,
            N,
            OPTIONS["tol"],
            OPTIONS["max_wall"],
            summary=sweep.summarize(ds),
            config=config,
        )
    )
    write_netcdf(ds, path)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("inspect")
    _phase_file(d / "results" / "rod_phase.nc", "rod", [0.7, 0.85], [3.0, 3.5, 4.0])
    _phase_file(d / "results" / "ring_phase.nc", "ring", [0.7, 0.85], [0.4, 1.0, 1.3])
    return d


def test_the_doc_covers_the_topics():
    text = DOC.read_text()
    for heading in (
        "## Opening the datasets",
        "## Selecting a point",
        "## The energy against ℓ at one v",
        "## Counting the statuses",
        "## Reading a contour (ρ, z)",
    ):
        assert heading in text, heading
    assert len(python_blocks(text)) >= 6


def test_the_snippets_run(workdir, monkeypatch, capsys):
    monkeypatch.chdir(workdir)
    namespace = {"__name__": "inspect_doc"}
    try:
        for i, block in enumerate(python_blocks(DOC.read_text())):
            exec(compile(block, f"{DOC.name}, python block {i + 1}", "exec"), namespace)
    finally:
        plt.close("all")
    out = capsys.readouterr().out
    # what the snippets selected and printed
    assert float(namespace["point"]["ell"]) == 3.5  # nearest to 3.4
    assert "took v = 0.7 ell = 3.5" in out
    summary = json.loads(namespace["rod"].attrs["summary"])
    assert f"'points': {summary['points']}" in out
    assert re.search(r"^converged\s+\d+$", out, re.M), out
    assert namespace["k"] >= 0 and namespace["rho"].size == N + 1
    assert namespace["h"].shape == (N + 1,)
    for figure in ("energy_against_ell.png", "ring_contour.png"):
        assert (workdir / figure).stat().st_size > 1000, figure

"""Checks of a workflow config (vesicle.pipeline.config.validate_config), with and without
Snakemake,
and what a config runs.

Every bad config is refused with the key path and the reason; the shipped configs pass;
the module's constants are those of the solvers; and ``snakemake -n`` stops on a bad config
at parse time, before any job.

What a config runs is read from Snakemake itself: the Snakefile's ``settings`` job, run on
the config as Snakemake loads and merges it, writes the N, grids, inits and tolerances
that every family of jobs gets.  Each shipped config's header states them (``runs:``),
config/README.md states those of a config that names no key, and its key table the
schema's defaults; the tests hold them against each other.
"""

import copy
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from vesicle.pipeline.config import (
    CURVES_V_START,
    FAMILY_INITS,
    N_MIN,
    ROD_LENGTH_MAX,
    ConfigError,
    validate_config,
)

ROOT = Path(__file__).resolve().parents[1]
TEST_CONFIG = ROOT / ".test" / "config" / "config.yaml"
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"
CONFIG_README = ROOT / "config" / "README.md"
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]


def _config(**changes):
    """The test config (.test/config/config.yaml) with ``changes``: keys are paths with
    '__' between the parts."""
    cfg = yaml.safe_load(TEST_CONFIG.read_text())
    for key, value in changes.items():
        *parents, last = key.split("__")
        node = cfg
        for part in parents:
            node = node.setdefault(part, {})
        node[last] = value
    return cfg


def _problems(cfg):
    with pytest.raises(ConfigError) as err:
        validate_config(cfg)
    return err.value


@pytest.mark.parametrize(
    "path", ["config/config.yaml", "config/paper.yaml", ".test/config/config.yaml"]
)
def test_shipped_configs_pass(path):
    validate_config(yaml.safe_load((ROOT / path).read_text()))


def test_missing_sections_are_not_checked():
    validate_config({})


def test_the_schema_defaults_pass():
    validate = pytest.importorskip("snakemake.utils").validate
    cfg = {}
    validate(cfg, str(SCHEMA))  # fills in every default
    assert cfg["rod"]["v"] and cfg["ring"]["r"]
    validate_config(cfg)


@pytest.mark.parametrize(
    ("changes", "path", "words"),
    [
        # reversed, zero-step and empty grids
        ({"ring__r": {"start": 1.0, "stop": 0.5, "step": 0.05}}, "ring.r.stop", ["below start"]),
        ({"rod__ell": {"start": 2.0, "stop": 5.0, "step": 0.0}}, "rod.ell.step", ["> 0"]),
        ({"rod__ell": {"start": 2.0, "stop": 5.0, "step": -0.5}}, "rod.ell.step", ["> 0"]),
        ({"rod__ell": []}, "rod.ell", ["empty"]),
        ({"ring__r": {"start": 0.4, "stop": 1.2}}, "ring.r.step", ["missing"]),
        (
            {"rod_figures__fig1__ell": {"start": 4, "stop": 3, "step": 1}},
            "rod_figures.fig1.ell.stop",
            ["below start"],
        ),
        (
            {"ring_figures__r": {"start": 0.4, "stop": 0.2, "step": 0.1}},
            "ring_figures.r.stop",
            ["below start"],
        ),
        # list grids: repeated, decreasing, out of range
        ({"rod__ell": [2.5, 3.5, 3.5]}, "rod.ell[2]", ["duplicate", "3.5", "rod.ell[1]"]),
        ({"ring__r": [0.4, 0.8 + 1e-12]}, None, None),  # distinct values: fine
        ({"ring__r": [0.4, 0.4 + 1e-12]}, "ring.r[1]", ["duplicate"]),  # equal once rounded
        ({"rod__ell": [2.5, 4.5, 3.5]}, "rod.ell[2]", ["increase", "3.5", "4.5"]),
        ({"ring__r": [0.0, 0.4]}, "ring.r[0]", ["ring radius", "> 0"]),
        ({"ring__r": {"start": -0.1, "stop": 1.0, "step": 0.1}}, "ring.r.start", ["> 0"]),
        ({"rod__ell": {"start": 90, "stop": 110, "step": 5}}, "rod.ell.stop", ["(0, 100]"]),
        ({"rod__ell": [2.0, float("nan")]}, "rod.ell[1]", ["finite"]),
        # reduced volumes
        ({"rod__v": [0.7, 1.5]}, "rod.v[1]", ["1.5", "(0, 1]"]),
        ({"ring__v": [0.0]}, "ring.v[0]", ["(0, 1]"]),
        ({"ring__v": [0.7, 0.85, 0.7]}, "ring.v[2]", ["duplicate", "ring.v[0]"]),
        ({"rod__v": []}, "rod.v", ["empty"]),
        ({"ring_figures__v": 1.2}, "ring_figures.v", ["(0, 1]"]),
        ({"rod_figures__fig2": {"v": -0.7}}, "rod_figures.fig2.v", ["(0, 1]"]),
        ({"typical_shapes__rod": [{"v": 2.0, "ell": 3.5}]}, "typical_shapes.rod[0].v", ["(0, 1]"]),
        # initial shapes of the wrong family
        (
            {"rod__inits": ["symmetric", "prolate"]},
            "rod.inits[1]",
            ["prolate", "symmetric, asymmetric"],
        ),
        (
            {"ring__inits": ["symmetric"]},
            "ring.inits[0]",
            ["symmetric", "prolate, oblate, asymmetric"],
        ),
        ({"ring__inits": ["oblate", "oblate"]}, "ring.inits[1]", ["duplicate"]),
        (
            {"typical_shapes__ring": [{"v": 0.7, "r": 0.4, "init": "symmetric"}]},
            "typical_shapes.ring[0].init",
            ["ring"],
        ),
        (
            {"ring_figures__insets": [{"init": "pear", "r": 0.4}]},
            "ring_figures.insets[0].init",
            ["pear"],
        ),
        # N odd or too small
        ({"N": 33}, "N", ["odd", "even"]),
        ({"N": 8}, "N", ["too small", ">= 16"]),
        ({"N": 48.0}, "N", ["integer"]),
        ({"rod_figures__N": 31}, "rod_figures.N", ["odd"]),
        ({"ring_figures__N": 12}, "ring_figures.N", ["too small"]),
        ({"rod__N": 95}, "rod.N", ["odd"]),
        ({"ring__N": 10}, "ring.N", ["too small"]),
        ({"rod__N": None}, None, []),
        ({"impurity__n": 25}, "impurity.n", ["odd"]),
        # the traced boundaries: a start volume in (0, 1] and in the range of the
        # boundaries' volumes (the test config's [0.7, 0.85]), a positive budget
        ({"curves__rod__v_start": 1.5}, "curves.rod.v_start", ["1.5", "(0, 1]"]),
        ({"curves__rod__v_start": 0.0}, "curves.rod.v_start", ["(0, 1]"]),
        ({"curves__rod__v_start": "high"}, "curves.rod.v_start", ["number"]),
        (
            {"curves__ring__v_start": 0.6},
            "curves.ring.v_start",
            ["0.6", "[0.7, 0.85]", "ring.v (boundaries.ring.v is null)"],
        ),
        ({"curves__ring__v_start": 0.9}, "curves.ring.v_start", ["[0.7, 0.85]"]),
        (
            {"boundaries__rod__v": [0.75, 0.8], "curves__rod__v_start": 0.7},
            "curves.rod.v_start",
            ["[0.75, 0.8]", "boundaries.rod.v"],
        ),
        ({"curves__ring__v_start": 0.8}, None, []),  # inside the range, off the volumes
        ({"curves__ring__v_start": 0.85}, None, []),  # an end of the range
        ({"curves__ring__v_start": None}, None, []),  # 0.7 moved into the range
        ({"boundaries__rod__v": [0.8], "curves__rod__v_start": 0.7}, None, []),  # not traced
        ({"curves__ring__max_wall": 0.0}, "curves.ring.max_wall", ["> 0"]),
        ({"curves__rod__max_wall": -5.0}, "curves.rod.max_wall", ["> 0"]),
        ({"curves__rod__max_wall": "long"}, "curves.rod.max_wall", ["number"]),
        ({"curves__ring__max_wall": float("inf")}, "curves.ring.max_wall", ["finite"]),
        ({"curves__rod": 0.7}, "curves.rod", ["mapping"]),
    ],
)
def test_bad_config_names_the_key_and_the_reason(changes, path, words):
    cfg = _config(**changes)
    if path is None:
        validate_config(cfg)
        return
    err = _problems(cfg)
    assert err.path == path, err.problems
    message = str(err)
    assert message.startswith(f"{path}: "), message
    for word in words:
        assert word in err.reason, err.reason


def test_every_problem_is_listed():
    cfg = _config(N=31, ring__r={"start": 1.0, "stop": 0.5, "step": 0.05}, rod__inits=["oblate"])
    err = _problems(cfg)
    assert [p for p, _ in err.problems] == ["N", "rod.inits[0]", "ring.r.stop"]
    message = str(err)
    assert message.startswith("3 problems:")
    assert all(f"  {p}: " in message for p, _ in err.problems)


def test_the_config_is_not_changed():
    cfg = _config(rod__ell=[2.5, 3.5])
    before = copy.deepcopy(cfg)
    validate_config(cfg)
    assert cfg == before


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"ring__rr": [0.4]}, ["rr"]),  # an unknown key
        ({"Nn": 48}, ["Nn"]),
        ({"N": 33}, ["33"]),  # N odd
        ({"N": 8}, ["8"]),  # N too small
        ({"curves__rod__vstart": 0.7}, ["vstart"]),
        ({"curves__ring__v_start": 1.5}, ["1.5"]),
        ({"curves__ring__v_start": 0}, ["0"]),
        ({"curves__rod__max_wall": 0}, ["0"]),
        ({"curves__rod__max_wall": None}, ["None"]),
    ],
)
def test_the_schema_refuses_unknown_keys_and_bad_n(changes, words):
    """Unknown keys are the schema's to refuse (validate_config looks only at known ones)."""
    pytest.importorskip("snakemake")
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    with pytest.raises(WorkflowError) as err:
        validate(_config(**changes), str(SCHEMA))
    message = str(err.value) + "".join(str(a) for a in err.value.args)
    for word in words:
        assert word in message, message


def test_constants_are_the_solvers():
    from vesicle.errors import ParameterError
    from vesicle.filaments import ring, rod
    from vesicle.model import shapes
    from vesicle.model.dynamics import Problem
    from vesicle.pipeline import sweep, traced_boundaries

    assert {name: sweep.FAMILIES[name].inits for name in FAMILY_INITS} == FAMILY_INITS
    assert tuple(rod.BRANCH_INITS) == FAMILY_INITS["rod"]
    assert (*ring.BRANCHES, "asymmetric") == FAMILY_INITS["ring"]
    assert shapes.N_MIN == N_MIN
    assert traced_boundaries.V_START == CURVES_V_START
    Problem(mode="area_volume", v=0.7, rod=ROD_LENGTH_MAX)
    with pytest.raises(ParameterError):
        Problem(mode="area_volume", v=0.7, rod=ROD_LENGTH_MAX * 1.001)


def test_snakemake_refuses_a_bad_config_before_any_job(tmp_path):
    """`snakemake -n` on a reversed ring grid stops at parse time with the key path."""
    pytest.importorskip("snakemake")
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        yaml.safe_dump(_config(ring__r={"start": 1.0, "stop": 0.5, "step": 0.05}), sort_keys=False)
    )
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(ROOT / "Snakefile"),
        "--directory",
        str(tmp_path),
        "-n",
        "--configfile",
        str(bad),
    ]
    proc = subprocess.run(
        cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300, env=os.environ.copy()
    )
    message = proc.stdout + proc.stderr
    assert proc.returncode != 0, message
    assert "Error validating config" in message, message
    assert "ring.r.stop" in message and "below start" in message, message
    assert "rule branches" not in message, message  # no job was planned
    assert not (tmp_path / "results").exists()
    assert not (tmp_path / "logs").exists()


# --------------------------------------------------------------------------- what a config runs


def stated_runs(text: str) -> dict:
    """The ``runs:`` block of a config's header (comment lines ``# runs:`` and ``#   ...``)
    or of a ``yaml`` block of config/README.md, as a mapping."""
    lines = [line[2:] if line.startswith("# ") else line for line in text.splitlines()]
    start = lines.index("runs:")
    block = []
    for line in lines[start + 1 :]:
        if not line.startswith("  "):
            break
        block.append(line)
    return yaml.safe_load("\n".join(block))


def run_settings(workdir: Path, *configfiles: Path) -> dict:
    """What Snakemake runs: the output of the Snakefile's ``settings`` job run in
    ``workdir`` with ``configfiles`` (none: the run's own config/config.yaml), the config
    files read (``config_files``) and every family's settings (``runs``)."""
    pytest.importorskip("snakemake")
    cmd = [*SNAKEMAKE, "--directory", str(workdir), "-j", "1", "results/settings.json"]
    if configfiles:
        cmd += ["--configfile", *map(str, configfiles)]
    proc = subprocess.run(
        cmd, cwd=workdir, capture_output=True, text=True, timeout=300, env=os.environ.copy()
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads((workdir / "results" / "settings.json").read_text())


def _same(value):
    """A stated or effective value in one spelling: a grid as its values (rounded as the
    jobs round them), a number as a float."""
    from vesicle.pipeline.sweep import grid_from_spec

    if isinstance(value, dict) and set(value) == {"start", "stop", "step"}:
        return tuple(grid_from_spec(value).tolist())
    if isinstance(value, list) and all(isinstance(x, int | float) for x in value):
        return tuple(round(float(x), 10) for x in value)
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    return value


def assert_runs(effective: dict, stated: dict, name: str) -> None:
    """Every family's effective settings are those ``stated``, key for key."""
    assert sorted(stated) == sorted(effective), f"{name}: families {sorted(stated)}"
    for family, values in effective.items():
        assert sorted(stated[family]) == sorted(values), f"{name}: keys of {family}"
        for key, value in values.items():
            assert _same(stated[family][key]) == _same(value), (
                f"{name}: {family}.{key}: the header states {stated[family][key]}, "
                f"the jobs get {value}"
            )


@pytest.fixture
def workdir(tmp_path):
    """A working directory holding a copy of config/: a run that read config/config.yaml
    besides the config it was given would show it."""
    shutil.copytree(ROOT / "config", tmp_path / "config")
    return tmp_path


def test_the_default_run_runs_what_config_yaml_states(workdir):
    """`snakemake -j 2` reads config/config.yaml of the working directory, and only it."""
    stated = stated_runs((ROOT / "config" / "config.yaml").read_text())
    got = run_settings(workdir)
    assert got["config_files"] == ["config/config.yaml"]
    assert_runs(got["runs"], stated, "config/config.yaml")


def test_the_paper_config_runs_what_it_states(workdir):
    """N = 120 everywhere, the rod included: config/config.yaml's rod.N is not merged in."""
    stated = stated_runs((ROOT / "config" / "paper.yaml").read_text())
    paper = workdir / "config" / "paper.yaml"
    got = run_settings(workdir, paper)
    assert got["config_files"] == [str(paper)]
    assert_runs(got["runs"], stated, "config/paper.yaml")


def test_the_test_config_runs_what_it_states(tmp_path):
    """The template's way: `snakemake --directory .test` reads .test/config/config.yaml."""
    shutil.copytree(ROOT / ".test", tmp_path / ".test")
    stated = stated_runs(TEST_CONFIG.read_text())
    got = run_settings(tmp_path / ".test")
    assert got["config_files"] == ["config/config.yaml"]  # that of the working directory
    assert_runs(got["runs"], stated, ".test/config/config.yaml")


def test_a_config_of_ones_own_gets_the_documented_defaults(workdir):
    """A config naming only rod.ell runs every other setting at the defaults that
    config/README.md states, never at a shipped config's values."""
    mine = workdir / "mine.yaml"
    ell = {"start": 4.0, "stop": 4.2, "step": 0.1}
    mine.write_text(yaml.safe_dump({"rod": {"ell": ell}}))
    got = run_settings(workdir, mine)
    assert got["config_files"] == [str(mine)]
    stated = stated_runs(CONFIG_README.read_text())
    default_run = stated_runs((ROOT / "config" / "config.yaml").read_text())
    assert stated["rod"]["N"] != default_run["rod"]["N"]  # so that a merge would show
    stated["rod"]["ell"] = ell
    assert_runs(got["runs"], stated, "a config naming only rod.ell")


def _schema_paths(schema: dict, node: dict, prefix: str = "") -> list[str]:
    """The key path of every property of the schema (through $ref and allOf)."""
    paths = []
    parts = [node, *node.get("allOf", [])]
    for part in list(parts):
        if "$ref" in part:
            parts.append(schema["$defs"][part["$ref"].rsplit("/", 1)[-1]])
    for part in parts:
        for key, sub in part.get("properties", {}).items():
            path = f"{prefix}{key}"
            paths.append(path)
            paths += _schema_paths(schema, sub, f"{path}.")
    return paths


def _readme_keys() -> dict:
    """``{key path: default}`` of the key tables of config/README.md."""
    keys = {}
    for line in CONFIG_README.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        if len(cells) == 3 and cells[0].startswith("`") and cells[1].startswith("`"):
            keys[cells[0].strip("`")] = yaml.safe_load(cells[1].strip("`"))
    return keys


def test_the_readme_describes_every_key_with_the_schemas_default():
    validate = pytest.importorskip("snakemake.utils").validate
    defaults: dict = {}
    validate(defaults, str(SCHEMA))
    keys = _readme_keys()
    schema = yaml.safe_load(SCHEMA.read_text())
    for path in _schema_paths(schema, schema):
        covered = path in keys or any(
            path.startswith(f"{k}.") or k.startswith(f"{path}.") for k in keys
        )
        assert covered, f"config/README.md does not describe {path}"
    for path, stated in keys.items():
        value = defaults
        for part in path.split("."):
            value = value[part]
        assert stated == value, f"{path}: config/README.md states {stated}, the schema {value}"

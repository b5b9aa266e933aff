"""Checks of a workflow config (vesicle.config.validate_config), with and without Snakemake.

Every bad config is refused with the key path and the reason; the shipped configs pass;
the module's constants are those of the solvers; and ``snakemake -n`` stops on a bad config
at parse time, before any job.
"""

import copy
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from vesicle.config import (
    FAMILY_INITS,
    N_MIN,
    ROD_LENGTH_MAX,
    ConfigError,
    validate_config,
)

ROOT = Path(__file__).resolve().parents[1]
TEST_CONFIG = ROOT / "config" / "test.yaml"
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"


def _config(**changes):
    """config/test.yaml with ``changes``: keys are paths with '__' between the parts."""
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


@pytest.mark.parametrize("name", ["config.yaml", "paper.yaml", "test.yaml"])
def test_shipped_configs_pass(name):
    validate_config(yaml.safe_load((ROOT / "config" / name).read_text()))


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
        ({"ring__inits": ["asymmetric"]}, "ring.inits[0]", ["asymmetric", "prolate, oblate"]),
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
    from vesicle import ring, rod, shapes, sweep
    from vesicle.dynamics import Problem
    from vesicle.errors import ParameterError

    assert {name: fam.inits for name, fam in sweep.FAMILIES.items()} == FAMILY_INITS
    assert tuple(rod.BRANCH_INITS) == FAMILY_INITS["rod"]
    assert tuple(ring.BRANCHES) == FAMILY_INITS["ring"]
    assert shapes.N_MIN == N_MIN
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
    assert "phase_branch" not in message, message  # no job was planned
    assert not (tmp_path / "results").exists()
    assert not (tmp_path / "logs").exists()

"""The workflow follows the layout of the snakemake-workflows template.

Read from the files, without running Snakemake:

* the defaults of the config live in workflow/schemas/config.schema.yaml alone: no rule
  file (Snakefile, workflow/rules/*.smk) and no script (workflow/scripts/*.py) reads a
  config key with a fallback (``config.get(key, default)``, ``config[...].get(key,
  default)``, ``config[...].get(key) or default``), and every key of the schema has a
  ``default`` or is required;
* config/README.md names every key of the schema;
* the test config is ``.test/config/config.yaml``, and .test/README.md says what it runs
  and how (``snakemake --directory .test``);
* nothing of the workflow touches ``sys.path`` (the environment installs the package);
* each script of workflow/scripts is the ``script:`` of one rule, or a module those
  scripts import that no rule runs; none carries a command line of its own.

Each detector is also shown to find what it looks for, on a snippet.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"
CONFIG_README = ROOT / "config" / "README.md"
RULE_FILES = [ROOT / "Snakefile", *sorted((ROOT / "workflow" / "rules").glob("*.smk"))]
SCRIPTS = sorted((ROOT / "workflow" / "scripts").glob("*.py"))


def _rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


# --------------------------------------------------------------------------- fallbacks

#: ``config...get(`` with a second argument in a rule file: the call's text up to the
#: closing parenthesis of a one-line call
_SMK_GET = re.compile(r"\bconfig\b[\w\[\]\"'. ]*\.get\(([^()\n]*)\)")
_SMK_GET_OR = re.compile(r"\bconfig\b[\w\[\]\"'. ]*\.get\([^()\n]*\)\s+or\b")


def smk_fallbacks(text: str) -> list[str]:
    """The lines of a rule file that read a config key with a fallback default."""
    found = []
    for number, line in enumerate(text.splitlines(), 1):
        code = line.split("#", 1)[0]
        calls = [m.group(1) for m in _SMK_GET.finditer(code)]
        if any("," in args for args in calls) or _SMK_GET_OR.search(code):
            found.append(f"{number}: {line.strip()}")
    return found


def _mentions_config(node: ast.AST) -> bool:
    return any(
        (isinstance(n, ast.Name) and n.id == "config")
        or (isinstance(n, ast.Attribute) and n.attr == "config")
        for n in ast.walk(node)
    )


def _is_config_get(node: ast.AST) -> bool:
    return (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr in ("get", "setdefault")
        and _mentions_config(node.func.value)
    )


def script_fallbacks(source: str) -> list[str]:
    """The lines of a script that read a config key (``snakemake.config``, ``smk.config``,
    a name ``config``) with a fallback: a second argument or a ``default=`` of ``.get``,
    or ``.get(...) or <default>``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if (_is_config_get(node) and (len(node.args) > 1 or node.keywords)) or (
            isinstance(node, ast.BoolOp)
            and isinstance(node.op, ast.Or)
            and _is_config_get(node.values[0])
        ):
            found.append(f"{node.lineno}: {ast.get_source_segment(source, node)}")
    return found


def test_the_detectors_find_a_fallback():
    assert smk_fallbacks('n = config["rod"].get("N", 48)\n')
    assert smk_fallbacks('n = config.get("N", 48)\n')
    assert smk_fallbacks('n = config["rod"].get("N") or 48\n')
    assert not smk_fallbacks('n = config["rod"]["N"]\nx = job.get("c0", 0.0)\n')
    assert not smk_fallbacks('n = config["rod"].get("N")  # , a comment\n')
    assert script_fallbacks('n = snakemake.config["dask"].get("workers", 1)\n')
    assert script_fallbacks('n = smk.config.get("N", default=48)\n')
    assert script_fallbacks('n = config["figures"].get("dpi") or 150\n')
    assert not script_fallbacks('n = smk.config["dask"]["workers"]\nc = job.get("c0", 0.0)\n')


@pytest.mark.parametrize("path", RULE_FILES, ids=_rel)
def test_no_rule_file_reads_a_config_key_with_a_default(path):
    found = smk_fallbacks(path.read_text())
    assert not found, f"{_rel(path)}: defaults belong in the schema: {found}"


@pytest.mark.parametrize("path", SCRIPTS, ids=_rel)
def test_no_script_reads_a_config_key_with_a_default(path):
    found = script_fallbacks(path.read_text())
    assert not found, f"{_rel(path)}: defaults belong in the schema: {found}"


# --------------------------------------------------------------------------- the schema


def _resolve(schema: dict, node: dict) -> list[dict]:
    """``node`` and the definitions it draws on ($ref, allOf), each once."""
    parts = [node]
    if "$ref" in node:
        parts += _resolve(schema, schema["$defs"][node["$ref"].rsplit("/", 1)[-1]])
    for sub in node.get("allOf", []):
        parts += _resolve(schema, sub)
    return parts


def schema_keys(schema: dict, node: dict | None = None, prefix: str = "") -> dict[str, bool]:
    """``{key path: has a default or is required}`` of every key of the schema, through
    $ref and allOf (the keys of a mapping, not the fields of the entries of a list)."""
    node = schema if node is None else node
    parts = _resolve(schema, node)
    required = {key for part in parts for key in part.get("required", [])}
    names = dict.fromkeys(key for part in parts for key in part.get("properties", {}))
    out: dict[str, bool] = {}
    for key in names:
        defs = [part["properties"][key] for part in parts if key in part.get("properties", {})]
        subs = [d for sub in defs for d in _resolve(schema, sub)]
        path = f"{prefix}{key}"
        out[path] = key in required or any("default" in d for d in subs)
        for sub in defs:
            out.update(schema_keys(schema, sub, f"{path}."))
    return out


def test_the_key_walk_sees_a_key_without_default():
    schema = {
        "$defs": {"part": {"properties": {"a": {"default": 1}, "b": {"type": "number"}}}},
        "properties": {"s": {"$ref": "#/$defs/part", "default": {}}},
    }
    assert schema_keys(schema) == {"s": True, "s.a": True, "s.b": False}
    schema["$defs"]["part"]["required"] = ["b"]
    assert schema_keys(schema)["s.b"]


def test_every_schema_key_has_a_default_or_is_required():
    schema = yaml.safe_load(SCHEMA.read_text())
    keys = schema_keys(schema)
    assert {"N", "rod.ell", "boundaries.ring.max_wall", "impurity.runs.fig9.p"} <= set(keys)
    missing = [path for path, ok in keys.items() if not ok]
    assert not missing, f"keys of the schema without a default (and not required): {missing}"


def test_config_readme_names_every_schema_key():
    schema = yaml.safe_load(SCHEMA.read_text())
    text = CONFIG_README.read_text()
    named = set(re.findall(r"`([\w.]+)`", text))

    def covered(path: str) -> bool:
        # the key itself, a key of its section, or (a field of a named mapping) its parent
        # and its own name
        parent, _, leaf = path.rpartition(".")
        return (
            path in named
            or any(n.startswith(f"{path}.") for n in named)
            or (parent in named and leaf in named)
        )

    missing = [path for path in schema_keys(schema) if not covered(path)]
    assert not missing, f"config/README.md does not name {missing}"


# --------------------------------------------------------------------------- .test


def test_the_test_config_is_where_the_template_puts_it():
    config = ROOT / ".test" / "config" / "config.yaml"
    assert isinstance(yaml.safe_load(config.read_text()), dict)
    readme = (ROOT / ".test" / "README.md").read_text()
    assert "--directory .test" in readme
    assert "config/config.yaml" in readme
    assert "--directory .test" in CONFIG_README.read_text()


# --------------------------------------------------------------------------- sys.path


def touches_sys_path(source: str) -> bool:
    return bool(re.search(r"\bsys\s*\.\s*path\b|\bPYTHONPATH\b|\bsite\.addsitedir\b", source))


def test_the_detector_finds_sys_path():
    assert touches_sys_path('sys.path.insert(0, "src")')
    assert touches_sys_path('os.environ["PYTHONPATH"] = "src"')
    assert not touches_sys_path("import sys\nsys.exit(1)")


@pytest.mark.parametrize("path", [*RULE_FILES, *SCRIPTS], ids=_rel)
def test_nothing_of_the_workflow_touches_sys_path(path):
    assert not touches_sys_path(path.read_text()), f"{_rel(path)} touches sys.path"


def test_the_environment_installs_the_package():
    env = yaml.safe_load((ROOT / "workflow" / "envs" / "vesicle.yaml").read_text())
    pip = [x for dep in env["dependencies"] if isinstance(dep, dict) for x in dep.get("pip", [])]
    # the repository, relative to workflow/envs
    assert any((ROOT / "workflow" / "envs" / p).resolve() == ROOT for p in pip), pip


# --------------------------------------------------------------------------- scripts

_RULE = re.compile(r"^(?:rule|checkpoint)\s+(\w+)\s*:", re.MULTILINE)
_SCRIPT = re.compile(r"^\s+script:\s*\n\s+[\"']([^\"']+)[\"']", re.MULTILINE)


def rule_scripts(text: str) -> dict[str, list[str]]:
    """``{script file name: [rules that run it]}`` of a rule file."""
    out: dict[str, list[str]] = {}
    starts = [(m.start(), m.group(1)) for m in _RULE.finditer(text)]
    for (start, rule), (end, _) in zip(starts, [*starts[1:], (len(text), "")]):
        for script in _SCRIPT.findall(text[start:end]):
            out.setdefault(Path(script).name, []).append(rule)
    return out


def _all_rule_scripts() -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for path in RULE_FILES:
        for script, rules in rule_scripts(path.read_text()).items():
            out.setdefault(script, []).extend(rules)
    return out


def test_the_script_reader_sees_a_shared_script():
    text = (
        'rule a:\n    output:\n        "x"\n    script:\n        "../scripts/s.py"\n\n\n'
        'rule b:\n    script:\n        "../scripts/s.py"\n'
    )
    assert rule_scripts(text) == {"s.py": ["a", "b"]}


def test_each_script_serves_one_rule():
    scripts = _all_rule_scripts()
    assert {"branches_job.py", "phase_data.py", "ring_figures.py"} <= set(scripts)
    shared = {script: rules for script, rules in scripts.items() if len(rules) > 1}
    assert not shared, f"scripts run by more than one rule: {shared}"
    names = {path.name for path in SCRIPTS}
    assert set(scripts) <= names, f"scripts named by the rules but missing: {set(scripts) - names}"


def _has_main(tree: ast.Module) -> bool:
    return any(
        isinstance(node, ast.If)
        and isinstance(node.test, ast.Compare)
        and isinstance(node.test.left, ast.Name)
        and node.test.left.id == "__name__"
        for node in tree.body
    )


@pytest.mark.parametrize("path", SCRIPTS, ids=_rel)
def test_a_script_is_a_rules_or_a_module_and_has_no_command_line(path):
    source = path.read_text()
    tree = ast.parse(source)
    imported = {
        alias.name.split(".")[0]
        for node in ast.walk(tree)
        if isinstance(node, ast.Import | ast.ImportFrom)
        for alias in (node.names if isinstance(node, ast.Import) else [ast.alias(node.module)])
    }
    assert not {"argparse", "click", "optparse"} & imported, f"{_rel(path)}: a command line"
    assert "sys.argv" not in source, f"{_rel(path)}: reads sys.argv"
    if path.name in _all_rule_scripts():
        assert _has_main(tree) and "snakemake" in source, f"{_rel(path)}: no Snakemake entry"
    else:
        # a module of the scripts (their shared drawing): imported by one, run by none
        assert not _has_main(tree), f"{_rel(path)}: an entry, but no rule runs it"
        users = [p for p in SCRIPTS if re.search(rf"^from {path.stem} import", p.read_text(), re.M)]
        assert users, f"{_rel(path)}: neither a rule's script nor imported by one"

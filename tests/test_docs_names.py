"""The docs name only what exists.

README.md, docs/*.md and config/README.md are read as text and every name they give of
something in the project is looked up where it is defined, without running anything:

* Python objects: ``vesicle.<module>.<name>`` anywhere, and in inline code a call or a
  dotted name ``module.name`` of a package module (``ring.relax_ring(``), a class
  attribute (``Problem.multipliers``) or a bare call ``name(`` (it must be defined
  somewhere in the project), and the ``from vesicle... import`` lines of the ```python
  blocks with the attributes used of the modules they import;
* workflow rules: the first column of a table headed ``rule``, ``rule `x```, ```x` rule``,
  ``-R x``, ``--forcerun x``, ``--set-resources x:``, against the ``rule NAME:`` lines of
  the Snakefile and workflow/rules/*.smk;
* config keys: a dotted name in inline code whose first part is a top-level key of
  workflow/schemas/config.schema.yaml (``boundaries.rod.max_wall``), and the first column
  of a table headed ``key`` (a key there may be given relative to its section);
* command-line flags: every ``--flag`` of a ``vesicle <command>`` line against the
  parser of vesicle.cli;
* files: a path of the repository (``workflow/rules/phase.smk``, ``tests/x.py::test_y``)
  must exist, and a path under ``results/``, ``logs/`` or ``benchmarks/`` must fit an
  output, log or benchmark of a rule (or a file a bench script writes).

A failure lists every stale name with its file and line.
"""

from __future__ import annotations

import ast
import builtins
import dataclasses
import importlib
import importlib.util
import itertools
import re
import types
from functools import cache
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), ROOT / "config" / "README.md"]
SRC = ROOT / "src" / "vesicle"


def _short_names() -> dict[str, tuple[str, ...]]:
    """The last part of every module and subpackage's name -> its dotted paths below
    vesicle (``geometry`` -> ``model.geometry``; ``branches`` -> two)."""
    out: dict[str, list[str]] = {}
    for p in sorted(SRC.rglob("*.py")):
        rel = p.relative_to(SRC).with_suffix("").parts
        if rel[-1] == "__init__":
            rel = rel[:-1]
        if rel and rel[-1] != "__main__":  # runs the command line when imported
            out.setdefault(rel[-1], []).append(".".join(rel))
    return {k: tuple(v) for k, v in out.items()}


SHORT_NAMES = _short_names()
MODULES = frozenset(SHORT_NAMES)
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"
RULE_FILES = [ROOT / "Snakefile", *sorted((ROOT / "workflow" / "rules").glob("*.smk"))]
#: top-level folders of the repository whose paths the docs may name
REPO_DIRS = ("src", "workflow", "tests", "bench", "config", "docs", "profiles", ".test", ".ci")
#: file endings that make a dotted name a file name, not an attribute
FILE_ENDINGS = ("py", "md", "nc", "yaml", "yml", "json", "smk", "png", "pdf", "tsv", "sh")
#: other packages, whose dotted names (``dask.distributed``, ``xarray.Dataset``) are theirs
OTHER_PACKAGES = frozenset(
    (
        "np",
        "numpy",
        "xr",
        "xarray",
        "plt",
        "matplotlib",
        "scipy",
        "snakemake",
        "dask",
        "distributed",
        "pacopy",
        "bice",
        "netCDF4",
        "yaml",
        "json",
        "os",
        "sys",
        "threadpoolctl",
    )
)


# --------------------------------------------------------------------------- reading the docs


@dataclasses.dataclass(frozen=True)
class Span:
    doc: str
    line: int
    text: str

    def where(self) -> str:
        return f"{self.doc}:{self.line}"


def _rel(path: Path) -> str:
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else path.name


@cache
def _text(path: Path) -> str:
    return path.read_text()


def _fences(text: str) -> list[tuple[str, int, str]]:
    """(language, first line number, body) of every fenced block."""
    out = []
    for m in re.finditer(r"^```([\w-]*)[^\n]*\n(.*?)^```", text, flags=re.S | re.M):
        out.append((m.group(1), text.count("\n", 0, m.start(2)) + 1, m.group(2)))
    return out


def _prose(text: str) -> str:
    """The text with its fenced blocks blanked (line numbers kept)."""
    return re.sub(r"^```.*?^```", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S | re.M)


def inline_spans(path: Path) -> list[Span]:
    prose = _prose(_text(path))
    spans = []
    for m in re.finditer(r"(`+)(.+?)\1", prose):
        if "\n" in m.group(2):
            continue
        spans.append(Span(_rel(path), prose.count("\n", 0, m.start()) + 1, m.group(2).strip()))
    return spans


def table_rows(path: Path) -> list[tuple[str, int, list[str]]]:
    """(header's first cell, line, cells) of every row of every table (outside fences)."""
    rows = []
    header = None
    for i, line in enumerate(_prose(_text(path)).splitlines(), start=1):
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        if header is None:
            header = cells[0].lower() if cells else ""
            continue
        if all(set(c) <= set("-: ") for c in cells):
            continue
        rows.append((header, i, cells))
    return rows


def _code_in(cell: str) -> list[str]:
    return [m.group(2).strip() for m in re.finditer(r"(`+)(.+?)\1", cell)]


# --------------------------------------------------------------------------- Python names


@cache
def _module(name: str):
    return importlib.import_module(f"vesicle.{name}")


def _submodule(path: str):
    """The module ``path`` if it is one (imported), else None."""
    try:
        return importlib.import_module(path)
    except ModuleNotFoundError as exc:
        if exc.name and path.startswith(exc.name):
            return None
        raise


@cache
def _package_tree() -> tuple[dict[str, set[str]], frozenset[str]]:
    """Class name -> attribute names defined in its body (methods, fields, class
    variables) over the package; and every name defined anywhere in the project's Python
    (functions, classes, assignments, keyword arguments) and every string constant of the
    package (dataset variables and JSON keys are named like calls: ``energy(time, s)``)."""
    classes: dict[str, set[str]] = {}
    names: set[str] = set(dir(builtins))
    files = [
        *SRC.rglob("*.py"),
        *(ROOT / "workflow" / "scripts").glob("*.py"),
        *(ROOT / "bench").glob("*.py"),
        *(ROOT / "docs").glob("*.py"),
    ]
    for path in files:
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names.add(node.name)
            if isinstance(node, ast.ClassDef):
                body = classes.setdefault(node.name, set())
                for item in ast.walk(node):
                    if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)):
                        body.add(item.name)
                    elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                        body.add(item.target.id)
                    elif isinstance(item, ast.Assign):
                        body.update(t.id for t in item.targets if isinstance(t, ast.Name))
                    elif (
                        isinstance(item, ast.Attribute)
                        and isinstance(item.value, ast.Name)
                        and item.value.id == "self"
                    ):
                        body.add(item.attr)
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                names.add(node.id)
            elif isinstance(node, ast.arg) or (isinstance(node, ast.keyword) and node.arg):
                names.add(node.arg)
            elif (
                SRC in path.parents
                and isinstance(node, ast.Constant)
                and isinstance(node.value, str)
                and re.fullmatch(r"[A-Za-z_]\w*", node.value)
            ):
                names.add(node.value)
    return classes, frozenset(names)


def _has_attr(obj, name: str) -> bool:
    if hasattr(obj, name):
        return True
    if isinstance(obj, type):
        if dataclasses.is_dataclass(obj) and name in {f.name for f in dataclasses.fields(obj)}:
            return True
        if any(name in getattr(k, "__annotations__", {}) for k in obj.__mro__):
            return True
        return name in _package_tree()[0].get(obj.__name__, set())
    return False


def resolve_python(parts: list[str]) -> str | None:
    """None if ``vesicle.<parts>`` exists (a module of any depth, then attributes), else
    what is missing."""
    if not parts:
        return None
    obj = importlib.import_module("vesicle")
    path = "vesicle"
    for i, name in enumerate(parts):
        module = _submodule(f"{path}.{name}") if isinstance(obj, types.ModuleType) else None
        if module is not None:
            obj = module
        elif _has_attr(obj, name):
            obj = getattr(obj, name, None)
            if obj is None:  # a field known from the class body only: nothing to look inside
                return None
        elif i == 0:
            return f"vesicle has no module or attribute {name!r}"
        else:
            return f"{path} has no attribute {name!r}"
        path += f".{name}"
    return None


def resolve_short(parts: list[str]) -> str | None:
    """None if ``parts`` names something with its first part a module's short name
    (``rod.relax_rod``, ``geometry.Geometry``) under any of the modules of that name."""
    problems = [resolve_python([*full.split("."), *parts[1:]]) for full in SHORT_NAMES[parts[0]]]
    return None if None in problems else problems[0]


_VESICLE_REF = re.compile(r"(?<![\w/.~-])vesicle((?:\.[A-Za-z_]\w*)+)")


def _strip_file_ending(parts: list[str]) -> list[str] | None:
    """None for a file name (``vesicle.yaml``), else the parts."""
    return None if parts and parts[-1] in FILE_ENDINGS else parts


def python_refs(path: Path) -> list[tuple[str, str]]:
    """(where, problem) of the Python names of one doc that do not exist."""
    bad = []
    text = _text(path)
    # vesicle.<module>.<name> anywhere
    for m in _VESICLE_REF.finditer(text):
        parts = _strip_file_ending(m.group(1)[1:].split("."))
        if parts is None:
            continue
        problem = resolve_python(parts)
        if problem:
            line = text.count("\n", 0, m.start()) + 1
            bad.append((f"{_rel(path)}:{line}", f"`vesicle.{'.'.join(parts)}`: {problem}"))
    # inline code: module.name(, Class.attr(, name(
    classes, names = _package_tree()
    for span in inline_spans(path):
        for problem in _span_python_problems(span.text, classes, names):
            bad.append((span.where(), f"`{span.text}`: {problem}"))
    # ```python blocks: the imports from vesicle and the attributes of the modules used
    for lang, line, body in _fences(text):
        if lang != "python":
            continue
        for problem in _block_python_problems(body):
            bad.append((f"{_rel(path)}:{line}", problem))
    return bad


_DOTTED_CALL = re.compile(r"(?<![\w.\[\]'\")])((?:[A-Za-z_]\w*\.)*[A-Za-z_]\w*)\(")
_PURE_DOTTED = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)+")


def _span_python_problems(text: str, classes, names) -> list[str]:
    problems = []
    if text.startswith(("vesicle ", "python ", "snakemake ", ".venv/")):
        return problems  # command lines: see the flag and file checks
    candidates = [m.group(1) for m in _DOTTED_CALL.finditer(text)]
    if _PURE_DOTTED.fullmatch(text):
        candidates.append(text)
    for name in candidates:
        parts = name.split(".")
        if parts[0] == "vesicle" or (len(parts) > 1 and parts[0] in OTHER_PACKAGES):
            continue  # vesicle.*: checked on the whole text
        if parts[0] in MODULES and len(parts) > 1:
            if _strip_file_ending(parts) is None:
                continue
            problem = resolve_short(parts)
            if problem and not (parts[0] in config_top() and config_problem(name) is None):
                problems.append(problem)
        elif parts[0] in classes and len(parts) > 1:
            if parts[1] not in classes[parts[0]]:
                problems.append(f"no class {parts[0]} of the package has {parts[1]!r}")
        elif name.endswith(tuple(f".{e}" for e in FILE_ENDINGS)):
            continue
        elif re.fullmatch(r"_?[A-Z][a-z]\w*", parts[0]) and len(parts) > 1:
            problems.append(f"the package has no class {parts[0]}")
        elif (len(parts) == 1 or parts[0] not in config_top()) and parts[-1] not in names:
            problems.append(f"{parts[-1]!r} is defined nowhere in the project")
    return problems


def _block_python_problems(body: str) -> list[str]:
    problems = []
    try:
        tree = ast.parse(body)
    except SyntaxError:  # a signature listing: its import lines only
        lines = [ln for ln in body.splitlines() if re.match(r"(from|import) vesicle\b", ln)]
        tree = ast.parse("\n".join(lines))
    aliases: dict[str, list[str]] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "vesicle":
            base = node.module.split(".")[1:]
            for a in node.names:
                problem = resolve_python([*base, a.name])
                if problem:
                    problems.append(f"from {node.module} import {a.name}: {problem}")
                elif isinstance(_submodule(".".join(["vesicle", *base, a.name])), types.ModuleType):
                    aliases[a.asname or a.name] = [*base, a.name]
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "vesicle" and a.name != "vesicle":
                    problem = resolve_python(a.name.split(".")[1:])
                    if problem:
                        problems.append(f"import {a.name}: {problem}")
                    elif a.asname:
                        aliases[a.asname] = a.name.split(".")[1:]
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in aliases
        ):
            problem = resolve_python([*aliases[node.value.id], node.attr])
            if problem:
                problems.append(f"{node.value.id}.{node.attr}: {problem}")
    return problems


# --------------------------------------------------------------------------- rules


@cache
def rules() -> frozenset[str]:
    found = set()
    for path in RULE_FILES:
        found.update(re.findall(r"^(?:rule|checkpoint)\s+(\w+)\s*:", path.read_text(), re.M))
    return frozenset(found)


_RULE_MENTIONS = (
    re.compile(r"\brules? `(\w+)`"),
    re.compile(r"`(\w+)` rules?\b"),
    re.compile(r"(?:-R|--forcerun|--until|--omit-from)\s+`?(\w+)"),
    re.compile(r"--set-resources\s+`?(\w+):"),
)


def rule_refs(path: Path) -> list[tuple[str, str]]:
    bad = []
    for header, line, cells in table_rows(path):
        if header == "rule" and cells:
            for name in _code_in(cells[0]):
                if name not in rules():
                    bad.append((f"{_rel(path)}:{line}", f"rule `{name}` is not defined"))
    for i, line in enumerate(_text(path).splitlines(), start=1):
        for pattern in _RULE_MENTIONS:
            for name in pattern.findall(line):
                if name not in rules():
                    bad.append((f"{_rel(path)}:{i}", f"rule `{name}` is not defined"))
    return bad


# --------------------------------------------------------------------------- config keys


@cache
def _schema() -> dict:
    return yaml.safe_load(SCHEMA.read_text())


def _deref(node: dict) -> list[dict]:
    """The node and what it refers to or combines (``$ref``, ``allOf``, ``oneOf``, ...)."""
    out = [node]
    if "$ref" in node:
        name = node["$ref"].rsplit("/", 1)[-1]
        out += _deref(_schema()["$defs"][name])
    for key in ("allOf", "oneOf", "anyOf"):
        for sub in node.get(key, []):
            out += _deref(sub)
    return out


def _children(node: dict, name: str, named: bool = False) -> list[dict]:
    """The schema nodes of property ``name`` ("[]": an item; "*": any property); with
    ``named``, a name the schema does not list is not taken as one of its free names
    (``additionalProperties``)."""
    out = []
    for n in _deref(node):
        if name == "[]":
            if isinstance(n.get("items"), dict):
                out.append(n["items"])
            continue
        props = n.get("properties", {})
        if name == "*":
            out += list(props.values())
            if isinstance(n.get("additionalProperties"), dict):
                out.append(n["additionalProperties"])
        elif name in props:
            out.append(props[name])
        elif isinstance(n.get("additionalProperties"), dict) and not named:
            out.append(n["additionalProperties"])
    return out


@cache
def config_top() -> frozenset[str]:
    return frozenset(_schema()["properties"])


def _key_parts(key: str) -> list[str]:
    parts = []
    for piece in re.findall(r"[^.\[\]]+|\[[^\]]*\]", key):
        if piece.startswith("["):
            parts.append("[]")
        elif re.fullmatch(r"<[^>]*>|\*", piece):
            parts.append("*")
        else:
            parts.append(piece)
    return parts


def config_problem(key: str, nodes: list[dict] | None = None) -> str | None:
    """None if ``key`` (``boundaries.<family>.max_wall``, ``rod.ell[2]``) is a path of
    the schema (from ``nodes``, by default the root; from other nodes, a key relative to
    its section, its first part must be a listed name), else what is missing."""
    named = nodes is not None
    nodes = [_schema()] if nodes is None else nodes
    done = []
    for i, part in enumerate(_key_parts(key)):
        nodes = [c for n in nodes for c in _children(n, part, named and i == 0)]
        if not nodes:
            return f"the config schema has no key {'.'.join([*done, part])!r}"
        done.append(part)
    return None


@cache
def _all_schema_nodes() -> list[dict]:
    """Every object node of the schema (for keys given relative to their section)."""
    out, todo = [], [_schema()]
    while todo:
        node = todo.pop()
        for n in _deref(node):
            if n is not node and n in out:
                continue
            out.append(n)
            todo += list(n.get("properties", {}).values())
            if isinstance(n.get("additionalProperties"), dict):
                todo.append(n["additionalProperties"])
            if isinstance(n.get("items"), dict):
                todo.append(n["items"])
    return out


_KEY = re.compile(r"[A-Za-z_]\w*(?:\.(?:[A-Za-z_]\w*|<\w+>|\*)|\[\w*\])+")


def config_refs(path: Path) -> list[tuple[str, str]]:
    bad = []
    for span in inline_spans(path):
        text = span.text
        top = text.split(".")[0].split("[")[0]
        if not _KEY.fullmatch(text) or top not in config_top():
            continue
        if top in OTHER_PACKAGES and importlib.util.find_spec(top) is not None:
            try:
                importlib.import_module(text)
                continue  # a module of another package (dask.distributed)
            except ImportError:
                pass
        parts = text.split(".")
        if parts[0] in MODULES and resolve_short(parts) is None:
            continue  # a module attribute (rod.relax_rod), not a key
        if _strip_file_ending(parts) is None:
            continue
        problem = config_problem(text)
        if problem:
            bad.append((span.where(), f"`{text}`: {problem}"))
    for header, line, cells in table_rows(path):
        if header != "key" or not cells:
            continue
        for key in _code_in(cells[0]):
            if not re.fullmatch(r"[\w.\[\]<>*]+", key):
                continue
            if config_problem(key) and config_problem(key, _all_schema_nodes()):
                bad.append((f"{_rel(path)}:{line}", f"`{key}`: {config_problem(key)}"))
    return bad


# --------------------------------------------------------------------------- flags


@cache
def _subparsers() -> dict:
    import argparse

    from vesicle.cli import build_parser

    parser = build_parser()
    (action,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(action.choices)


def _options(parser) -> set[str]:
    return {s for a in parser._actions for s in a.option_strings}


_COMMAND = re.compile(
    r"(?:^|[\s`(])(?:\.venv/bin/)?(?:vesicle|python -m vesicle\.cli)\s+"
    r"([a-z][a-z-]*[a-z])\b([^`\n#]*)"
)


def flag_refs(path: Path) -> list[tuple[str, str]]:
    bad = []
    for i, line in enumerate(_text(path).splitlines(), start=1):
        for m in _COMMAND.finditer(line):
            command, rest = m.group(1), m.group(2)
            if command not in _subparsers():
                if re.search(r"(^|\s)--\w", rest):  # a command line, not prose
                    bad.append((f"{_rel(path)}:{i}", f"vesicle has no command {command!r}"))
                continue
            known = _options(_subparsers()[command])
            for flag in re.findall(r"(?<![\w-])(--[a-z][\w-]*)", rest):
                if flag not in known:
                    bad.append((f"{_rel(path)}:{i}", f"`vesicle {command}` has no flag {flag}"))
    return bad


# --------------------------------------------------------------------------- files


def _expand(path: str) -> list[str]:
    """Brace alternatives expanded: ``fig3{a,b}.{png,pdf}`` -> four paths."""
    m = re.search(r"\{([^{}]*,[^{}]*)\}", path)
    if not m:
        return [path]
    return [
        p
        for alt in m.group(1).split(",")
        for p in _expand(path[: m.start()] + alt.strip() + path[m.end() :])
    ]


@cache
def _output_templates() -> list[list[re.Pattern]]:
    """Every results/, logs/, benchmarks/ path a rule or a bench script writes, as one
    regex per path component (a wildcard matches any text within a component, none
    included: a wildcard's constraint may allow the empty string, as the c0 tag of the
    curves files does)."""
    strings = []
    scripts = [*(ROOT / "bench").glob("*.py"), *(ROOT / "workflow" / "scripts").glob("*.py")]
    for path in [*RULE_FILES, *scripts]:
        text = path.read_text()
        strings += re.findall(r"[\"']((?:results|logs|benchmarks)/[^\"']*)[\"']", text)
    out = []
    for s in strings:
        comps = []
        for comp in s.split("/"):
            pieces = re.split(r"\{[^{}]*\}", comp)
            comps.append(re.compile(".*".join(re.escape(p) for p in pieces)))
        out.append(comps)
    return out


def _fits_output(path: str) -> bool:
    prefix = path.endswith(("/", "…", "..."))
    concrete = re.sub(r"<[^>]*>|\*|N(?=[._/])", "x7", path.rstrip("/…."))
    comps = [c for c in concrete.split("/") if c]
    for template in _output_templates():
        if len(comps) > len(template) or (not prefix and len(comps) != len(template)):
            continue
        if all(t.fullmatch(c) for t, c in zip(template, comps)):
            return True
    return False


_REPO_PATH = re.compile(
    r"(?<![\w/.~-])((?:" + "|".join(re.escape(d) for d in REPO_DIRS) + r")/[\w./{},<>*-]*[\w/>}*]"
    r"(?:::\w+)?)"
)
_OUTPUT_PATH = re.compile(r"(?<![\w/.~-])((?:results|logs|benchmarks)/[\w./{},<>*~…-]*)")


@cache
def _output_dirs() -> tuple[str, ...]:
    """Folders of the repository that a bench script writes (``bench/out``): not committed."""
    found = set()
    for path in (ROOT / "bench").glob("*.py"):
        found.update(re.findall(r"[\"'](bench/\w+)[\"']", path.read_text()))
    return tuple(sorted(d for d in found if not (ROOT / d).is_file()))


def file_refs(path: Path) -> list[tuple[str, str]]:
    bad = []
    for i, line in enumerate(_text(path).splitlines(), start=1):
        where = f"{_rel(path)}:{i}"
        for m in _REPO_PATH.finditer(line):
            ref = m.group(1)
            name, _, test = ref.partition("::")
            if re.search(r"[<>*]", name) or "results/" in name or name.startswith(_output_dirs()):
                continue  # a pattern, or an output (.test/results/, bench/out)
            for p in _expand(name):
                target = ROOT / p.rstrip(".")
                if not target.exists():
                    bad.append((where, f"{p}: no such file"))
                elif test and not re.search(rf"^\s*def {test}\(", target.read_text(), re.M):
                    bad.append((where, f"{p} has no test {test}"))
        for m in _OUTPUT_PATH.finditer(line):
            ref = m.group(1).rstrip(".,;:")
            if ref in ("results/", "logs/", "benchmarks/"):
                continue
            for p in _expand(ref):
                p = re.sub(r"(\.\w+)/(\.\w+)$", r"\1", p)  # fig4.png/.pdf
                if not _fits_output(p):
                    bad.append((where, f"{p}: no rule or bench script writes it"))
    return bad


# --------------------------------------------------------------------------- the tests


CHECKS = {
    "python": python_refs,
    "rules": rule_refs,
    "config": config_refs,
    "flags": flag_refs,
    "files": file_refs,
}


@pytest.mark.parametrize("kind", sorted(CHECKS))
def test_the_docs_name_only_what_exists(kind):
    bad = sorted(set(itertools.chain.from_iterable(CHECKS[kind](doc) for doc in DOCS)))
    assert not bad, f"{len(bad)} stale names:\n" + "\n".join(f"  {w}: {p}" for w, p in bad)


# the checks themselves: each finds what it is for, and passes what exists


def test_python_check_tells_existing_from_missing():
    assert resolve_python(["pipeline", "sweep", "compute_branches"]) is None
    assert resolve_python(["model", "gauge", "POINT_LOAD"]) is None
    assert resolve_python(["numerics", "continuation", "Settings", "ds_max"]) is None
    assert resolve_python(["filaments", "ring", "ring_branch_full"])
    assert resolve_python(["sweep", "compute_branches"])  # the flat layout is gone
    assert resolve_python(["nosuchmodule"])
    assert resolve_short(["gauge", "POINT_LOAD"]) is None
    assert resolve_short(["branches", "compute"]) is None  # rod's and ring's
    classes, names = _package_tree()
    assert _span_python_problems("ring.relax_ring(v, r, n)", classes, names) == []
    assert _span_python_problems("ring.solve_on_branch(ds, r)", classes, names)
    assert _span_python_problems("critical_length(ells, forces)", classes, names)
    assert _span_python_problems("relax_rod(problem)", classes, names) == []
    assert _span_python_problems("Problem.multipliers", classes, names) == []
    assert _span_python_problems("_OldSystem.lay.pack(rho)", classes, names)
    assert _block_python_problems("from vesicle.filaments import ring\nring.ring_branch(0.7)\n")
    assert _block_python_problems("from vesicle.pipeline import sweep\nsweep.grid_piece\n") == []
    assert _block_python_problems("from vesicle import sweep\n")


def test_rule_check_knows_the_rules():
    assert {"branches", "phase_data", "phase_figure_rod", "rod_fig1", "ring_fig3"} <= rules()
    assert "phase_branch" not in rules()


def test_config_check_follows_the_schema():
    assert config_problem("boundaries.rod.max_wall") is None
    assert config_problem("boundaries.<family>.max_wall") is None
    assert config_problem("ring.r.stop") is None
    assert config_problem("typical_shapes.ring[i].init") is None
    assert config_problem("impurity.runs.fig10.lam") is None
    assert config_problem("max_wall_per_point")
    assert config_problem("phase.force_zero_tol")
    assert config_problem("boundaries.rod.max_wall_per_point")
    assert config_problem("t_end", _all_schema_nodes()) is None


def test_each_check_finds_a_stale_name(tmp_path):
    doc = tmp_path / "stale.md"
    doc.write_text(
        "Run `vesicle plot results/rod_phase.nc --v 0.7 --nosuch 1`, then\n"
        "`snakemake -R phase_branch` and read `results/sweep/rod/v~0.7.nc` and\n"
        "`workflow/rules/boundaries.smk`; set `max_wall_per_point` or\n"
        "`boundaries.rod.max_wall_per_point`; call `ring.ring_branch_full(v)` or\n"
        "`vesicle.filaments.rod.rod_branch`.\n\n"
        "| rule | what |\n|---|---|\n| `phase_assemble` | joins |\n\n"
        "| key | meaning |\n|---|---|\n| `max_wall_per_point` | budget |\n"
    )
    found = {kind: " ".join(p for _, p in check(doc)) for kind, check in CHECKS.items()}
    assert "--nosuch" in found["flags"]
    assert "phase_branch" in found["rules"] and "phase_assemble" in found["rules"]
    assert "results/sweep" in found["files"] and "boundaries.smk" in found["files"]
    assert "boundaries.rod.max_wall_per_point" in found["config"]
    assert "`max_wall_per_point`" in found["config"]
    assert "ring_branch_full" in found["python"] and "rod_branch" in found["python"]
    ok = tmp_path / "ok.md"
    ok.write_text(
        "Run `vesicle plot results/rod_phase.nc --v 0.7 --ell 4.5 --out rod.png` and\n"
        "`snakemake -R branches`; read `results/branches/rod/N64/v~0.7.nc`; set\n"
        "`boundaries.rod.max_wall`; call `ring_branches.compute(v)`.\n"
    )
    assert all(check(ok) == [] for check in CHECKS.values())


def test_flag_and_file_checks():
    assert "--ell" in _options(_subparsers()["plot"])
    assert _fits_output("results/branches/rod/N64/v~0.7.nc")
    assert _fits_output("results/figures/fig2b_rod_phase.png")
    assert _fits_output("logs/branches/…")
    assert not _fits_output("results/sweep/rod/v~0.7.nc")
    assert not _fits_output("logs/sweep/…")

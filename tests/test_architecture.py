"""The package's layers (docs/architecture.md): every import of a module, at its top or
inside a function, goes to its own layer or a lower one, the graph of modules has no
cycle, and the modules and functions keep the sizes a reader can take in."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "vesicle"

#: the layer of each subpackage or top-level module (docs/architecture.md); vesicle.errors
#: is below all of them, the package's __init__ above
LAYERS = {
    "vesicle.errors": -1,
    "vesicle.numerics": 0,
    "vesicle.model": 1,
    "vesicle.solvers": 2,
    "vesicle.filaments": 3,
    "vesicle.impurities": 3,
    "vesicle.pipeline": 4,
    "vesicle.viewer": 5,
    "vesicle.cli": 6,
}
#: the largest module and function (docstring included), in lines
MODULE_LINES = 800
FUNCTION_LINES = 120


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _target(module: str, node: ast.ImportFrom) -> str | None:
    if node.level == 0:
        return node.module
    base = module.split(".")
    if MODULES[module].name != "__init__.py":
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(module: str) -> set[str]:
    """The vesicle modules ``module`` imports, wherever the import statement stands."""
    found = set()
    for node in ast.walk(ast.parse(MODULES[module].read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("vesicle"))
        elif isinstance(node, ast.ImportFrom):
            target = _target(module, node)
            if not target or not target.startswith("vesicle"):
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                found.add(sub if sub in MODULES else target)
    found.discard(module)
    return {name for name in found if name in MODULES}


GRAPH = {module: _imports(module) for module in MODULES}


def _layer(module: str) -> tuple[str, int]:
    for prefix in sorted(LAYERS, key=len, reverse=True):
        if module == prefix or module.startswith(prefix + "."):
            return prefix, LAYERS[prefix]
    if module == "vesicle":
        return module, max(LAYERS.values()) + 1
    raise AssertionError(f"{module} belongs to no layer of docs/architecture.md")


def test_every_module_belongs_to_a_layer():
    for module in MODULES:
        _layer(module)


def test_no_import_goes_up_a_layer_or_across_to_a_sibling():
    """A module imports from its own subpackage or from a lower layer; the two layer-3
    subpackages (filaments, impurities) do not import each other."""
    wrong = []
    for module, targets in GRAPH.items():
        home, layer = _layer(module)
        for target in targets:
            there, other = _layer(target)
            if other > layer or (other == layer and there != home):
                wrong.append(f"{module} (layer {layer}) imports {target} (layer {other})")
    assert not wrong, "\n".join(wrong)


def test_the_numerics_know_nothing_of_vesicles():
    for module, targets in GRAPH.items():
        if module.startswith("vesicle.numerics"):
            outside = {
                t for t in targets if not t.startswith(("vesicle.numerics", "vesicle.errors"))
            }
            assert not outside, f"{module} imports {sorted(outside)}"


def _cycle() -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(GRAPH[node]):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(GRAPH):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_the_imports_have_no_cycle():
    """No cycle between modules, counting the imports inside functions (a package's
    __init__ that re-exports its modules is an edge like any other)."""
    cycle = _cycle()
    assert cycle is None, " -> ".join(cycle)


def test_the_cycle_finder_finds_a_cycle(monkeypatch):
    monkeypatch.setitem(GRAPH, "vesicle.model.units", {"vesicle.model.geometry"})
    monkeypatch.setitem(GRAPH, "vesicle.model.geometry", {"vesicle.model.units"})
    assert _cycle() is not None


def _long_functions(path: Path) -> list[str]:
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            lines = node.end_lineno - node.lineno + 1
            if lines > FUNCTION_LINES:
                out.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines} lines)")
    return out


@pytest.mark.parametrize("module", sorted(MODULES))
def test_modules_and_functions_keep_their_size(module):
    path = MODULES[module]
    lines = len(path.read_text().splitlines())
    assert lines <= MODULE_LINES, f"{path.relative_to(ROOT)} has {lines} lines"
    assert not _long_functions(path)


def test_every_subpackage_is_described_in_docs_architecture():
    text = (ROOT / "docs" / "architecture.md").read_text()
    for prefix in LAYERS:
        assert f"`{prefix}" in text, f"docs/architecture.md does not describe {prefix}"


def test_the_readme_is_a_guide_of_at_most_300_lines_with_two_set_up_commands():
    """README.md: at most 300 lines; its set-up section gives two commands, one that runs
    the default pipeline and one that runs the tests, and .ci/run calls the test command
    as written there; its layout paragraph names every subpackage."""
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 300
    setup = text.split("## Set-up", 1)[1].split("\n## ", 1)[0]
    commands = [
        block.strip() for block in setup.split("```bash\n")[1:] for block in [block.split("```")[0]]
    ]
    assert len(commands) == 2, commands
    pipeline, tests = commands
    assert "snakemake -j2" in pipeline and "pip install" in pipeline
    assert "pytest" in tests and "pip install" in tests
    assert tests in (ROOT / ".ci" / "run").read_text()
    layout = text.split("## Layout", 1)[1].split("\n## ", 1)[0]
    for prefix in LAYERS:
        if prefix != "vesicle.errors":
            assert f"`{prefix}" in layout, f"README's layout does not describe {prefix}"

"""bench/run_all.py, the one writer of docs/benchmarks.md: ``--list`` names every script of
bench/ with its quick and full commands (or why it is not run), so that a new script
cannot be left out; nothing is run here."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUN_ALL = ROOT / "bench" / "run_all.py"


def _listing() -> tuple[int, str]:
    out = subprocess.run(
        [sys.executable, str(RUN_ALL), "--list"], capture_output=True, text=True, cwd=ROOT
    )
    return out.returncode, out.stdout


def _entries(text: str) -> dict[str, list[str]]:
    """The listing by script: the indented lines below each ``name.py: title`` line."""
    entries: dict[str, list[str]] = {}
    current = None
    for line in text.splitlines():
        if line and not line.startswith(" "):
            current = line.split(":", 1)[0]
            entries[current] = [line]
        elif current is not None:
            entries[current].append(line.strip())
    return entries


def test_list_names_every_bench_script_with_its_commands():
    code, text = _listing()
    assert code == 0, text
    entries = _entries(text)
    scripts = sorted(p.name for p in (ROOT / "bench").glob("*.py") if p.name != "run_all.py")
    assert scripts, "no bench scripts found"
    assert sorted(entries) == scripts
    for name, lines in entries.items():
        assert "NO ENTRY" not in lines[0], lines
        body = lines[1:]
        if any(line.startswith("not run: ") for line in body):
            assert len(body) == 1, (name, body)
            continue
        for mode in ("quick", "full"):
            commands = [line for line in body if line.startswith(f"{mode}: ")]
            assert commands, (name, mode, body)
            # the script itself runs in each mode (other scripts may run with it)
            assert any(f"python bench/{name}" in c for c in commands), (name, mode, commands)


def test_a_script_without_an_entry_is_named(tmp_path, monkeypatch):
    """A script added to bench/ without an entry in BENCHES shows up as missing: --list
    names it and exits 1, a run refuses to start."""
    sys.path.insert(0, str(RUN_ALL.parent))
    try:
        import run_all
    finally:
        sys.path.remove(str(RUN_ALL.parent))
    fake = tmp_path / "bench"
    fake.mkdir()
    for b in run_all.BENCHES:
        (fake / b.script).write_text("")
    (fake / "new_benchmark.py").write_text("")
    monkeypatch.setattr(run_all, "BENCH", fake)
    assert run_all.missing() == ["new_benchmark.py"]
    assert "new_benchmark.py: NO ENTRY" in run_all.listing()
    assert run_all.main(["--list"]) == 1
    assert run_all.main(["--quick", "--out", str(tmp_path / "b.md")]) == 2
    assert not (tmp_path / "b.md").exists()

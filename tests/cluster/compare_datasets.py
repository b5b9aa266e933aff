"""Compare the netCDF results of two workflow runs, leaving out what depends on the run.

    python tests/cluster/compare_datasets.py REFERENCE OTHER [--require rod_phase.nc ...]

REFERENCE and OTHER are two netCDF files, or two folders whose ``*.nc`` files (searched
recursively) are compared pairwise by relative path; both folders must hold the same
files. Left out of the comparison:

* variables whose name contains ``wall_time``;
* entries that are timings, dates or hosts, by name (``wall_time``, ``total_branch_wall``,
  ``elapsed``, ``hostname``, ...): attributes, global or of a variable, and keys inside
  JSON held by an attribute or by a text variable (such as the provenance of each branch);
* the ``dask`` section of a stored configuration (the scheduler address differs from run
  to run by design).

Everything else must agree: the same variables, coordinates, dims and attributes, equal
integers and strings, and floats within ``--rtol``/``--atol`` (NaN equals NaN). A JSON
text that was cut off when written (a netCDF string width too small for it) is compared
over the entries it kept, with a note.

Prints one line per file (``equal``, ``different`` with the differences, or ``missing``);
exits 1 if any file differs or is missing.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

# names of attributes (or of keys inside JSON) that depend on the run
VOLATILE = re.compile(
    r"wall_time|(^|_)(median|mean|total|min)_(\w+_)?wall(_|$)"
    r"|elapsed|duration|timestamp|date_created|(^|_)(host|node)(name)?$|(^|_)pid$",
    re.IGNORECASE,
)
# keys of a stored configuration that say how the run was executed, not what it computed
EXECUTION_KEYS = {"dask"}

_DECODER = json.JSONDecoder()
_SPACE = re.compile(r"\s*")


def is_volatile(name: str) -> bool:
    return bool(VOLATILE.search(name))


def parse_json_object(text: str) -> tuple[dict, bool] | None:
    """The entries of a JSON object held as text, and whether the text was cut off (then
    only the entries known to be complete). None if the text is not a JSON object."""
    if not text.startswith("{"):
        return None
    try:
        value = json.loads(text)
    except ValueError:
        pass
    else:
        return (value, False) if isinstance(value, dict) else None
    entries: dict = {}
    i = 1
    while True:
        i = _SPACE.match(text, i).end()
        try:
            key, i = _DECODER.raw_decode(text, i)
            i = _SPACE.match(text, i).end()
            if text[i] != ":":
                return None
            value, i = _DECODER.raw_decode(text, _SPACE.match(text, i + 1).end())
            i = _SPACE.match(text, i).end()
            separator = text[i]
        except (ValueError, IndexError):
            # the text ends inside this entry (or right after it: a number may be cut)
            return entries, True
        if separator != "," or not isinstance(key, str):
            return None  # an object closed early, with text after it: not JSON
        entries[key] = value
        i += 1


def clean(value: Any) -> Any:
    """A value without its volatile keys, JSON text parsed (cut-off JSON left as text)."""
    if isinstance(value, str) and value[:1] in "{[":
        try:
            value = json.loads(value)
        except ValueError:
            return value
    if isinstance(value, dict):
        return {
            k: clean(v)
            for k, v in value.items()
            if not is_volatile(str(k)) and k not in EXECUTION_KEYS
        }
    if isinstance(value, list | tuple):
        return [clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return [clean(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        return value.item()
    return value


def clean_attrs(attrs: dict) -> dict:
    return {k: clean(v) for k, v in attrs.items() if not is_volatile(k)}


def differences(a: Any, b: Any, rtol: float, atol: float, where: str) -> list[str]:
    """Where two cleaned values differ (floats within tolerance)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = [f"{where}.{k}: only in one run" for k in sorted(set(a) ^ set(b), key=str)]
        for k in a.keys() & b.keys():
            out += differences(a[k], b[k], rtol, atol, f"{where}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: lengths {len(a)} and {len(b)}"]
        out = []
        for i, (x, y) in enumerate(zip(a, b)):
            out += differences(x, y, rtol, atol, f"{where}[{i}]")
        return out
    numbers = (int, float)
    if (
        isinstance(a, numbers)
        and isinstance(b, numbers)
        and not isinstance(a, bool)
        and not isinstance(b, bool)
    ):
        if a == b or (math.isnan(a) and math.isnan(b)):
            return []
        if math.isclose(a, b, rel_tol=rtol, abs_tol=atol):
            return []
    elif a == b:
        return []
    return [f"{where}: {a!r} != {b!r}"]


def json_texts(variable: xr.DataArray) -> list[tuple[dict, bool]] | None:
    """The parsed entries of a text variable whose every value is a JSON object."""
    if variable.dtype.kind not in "OSU" or not variable.size:
        return None
    parsed = []
    for text in variable.values.flat:
        entries = parse_json_object(text.decode() if isinstance(text, bytes) else str(text))
        if entries is None:
            return None
        parsed.append(entries)
    return parsed


def compare_json_texts(
    name: str, a: list[tuple[dict, bool]], b: list[tuple[dict, bool]], rtol: float, atol: float
) -> list[str]:
    """Differences between two JSON text variables, element by element; an entry missing
    from a cut-off text is not a difference."""
    problems = []
    for index, ((x, x_cut), (y, y_cut)) in enumerate(zip(a, b)):
        x, y = clean(x), clean(y)
        if x_cut or y_cut:
            if (set(x) - set(y) and not y_cut) or (set(y) - set(x) and not x_cut):
                problems.append(f"{name}[{index}]: entries only in one run")
            keys = x.keys() & y.keys()
            x, y = {k: x[k] for k in keys}, {k: y[k] for k in keys}
        problems += differences(x, y, rtol, atol, f"{name}[{index}]")
    return problems


def compare_files(ref: Path, other: Path, rtol: float, atol: float) -> tuple[list[str], list[str]]:
    """The differences between two files, and notes on what was compared only in part."""
    with xr.open_dataset(ref) as a_raw, xr.open_dataset(other) as b_raw:
        a, b = a_raw.load(), b_raw.load()
    a = a.drop_vars([name for name in a.variables if "wall_time" in str(name)])
    b = b.drop_vars([name for name in b.variables if "wall_time" in str(name)])
    problems, notes = [], []

    # text variables holding JSON: compared entry by entry, then left out
    for name in sorted(set(a.data_vars) & set(b.data_vars), key=str):
        if a[name].shape != b[name].shape:
            continue  # reported by assert_allclose below
        a_json, b_json = json_texts(a[name]), json_texts(b[name])
        if a_json is None or b_json is None:
            continue
        problems += compare_json_texts(str(name), a_json, b_json, rtol, atol)
        if any(cut for _, cut in a_json + b_json):
            notes.append(
                f"{name}: JSON text cut off in the file (its string width is too small); "
                "compared over the entries kept"
            )
        a_attrs, b_attrs = a[name].attrs, b[name].attrs
        a, b = a.drop_vars(name), b.drop_vars(name)
        problems += differences(
            clean_attrs(a_attrs), clean_attrs(b_attrs), rtol, atol, f"{name}.attrs"
        )

    try:
        xr.testing.assert_allclose(a, b, rtol=rtol, atol=atol)
    except AssertionError as err:
        problems.append(str(err))
    problems += differences(clean_attrs(a.attrs), clean_attrs(b.attrs), rtol, atol, "attrs")
    for name in sorted(set(a.variables) & set(b.variables), key=str):
        problems += differences(
            clean_attrs(a[name].attrs), clean_attrs(b[name].attrs), rtol, atol, f"{name}.attrs"
        )
    return problems, notes


def pairs(ref: Path, other: Path) -> tuple[list[tuple[str, Path, Path]], list[str]]:
    """The (name, reference, other) files to compare, and the files found in one only."""
    if ref.is_file() or other.is_file():
        return [(ref.name, ref, other)], []
    ref_files = {p.relative_to(ref).as_posix() for p in ref.rglob("*.nc")}
    other_files = {p.relative_to(other).as_posix() for p in other.rglob("*.nc")}
    both = sorted(ref_files & other_files)
    only = [f"{name}: only in {ref}" for name in sorted(ref_files - other_files)]
    only += [f"{name}: only in {other}" for name in sorted(other_files - ref_files)]
    return [(name, ref / name, other / name) for name in both], only


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("reference", type=Path, help="netCDF file or folder")
    parser.add_argument("other", type=Path, help="netCDF file or folder")
    parser.add_argument("--rtol", type=float, default=1e-9, help="relative tolerance")
    parser.add_argument("--atol", type=float, default=1e-12, help="absolute tolerance")
    parser.add_argument(
        "--require",
        action="append",
        default=[],
        metavar="PATH",
        help="a file (relative to the folders) that must be among those compared",
    )
    args = parser.parse_args(argv)

    for path in (args.reference, args.other):
        if not path.exists():
            print(f"  missing: {path}")
            return 1
    todo, only = pairs(args.reference, args.other)
    failed = bool(only)
    for line in only:
        print(f"  missing: {line}")
    names = {name for name, _, _ in todo}
    for name in args.require:
        if name not in names:
            print(f"  missing: {name} (required)")
            failed = True
    if not todo:
        print(f"  missing: no netCDF files under {args.reference}")
        return 1
    for name, ref, other in todo:
        problems, notes = compare_files(ref, other, args.rtol, args.atol)
        for note in notes:
            print(f"  note: {name}: {note}")
        if problems:
            failed = True
            print(f"  different: {name}")
            for problem in problems:
                print("    " + problem.replace("\n", "\n    "))
        else:
            print(f"  equal: {name}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

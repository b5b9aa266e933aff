"""The ``vesicle`` command: its parser, the dispatch to the subcommands, the printed result.

Subcommands
-----------
relax      relax one vesicle (free, with a rod or with a ring) and print or store the result
limits     geometric limits at a reduced volume: ring radii, the longest rod, the capped
           cylinder
stability  linear stability of the sphere with curvature-coupled impurities (Eqs. 24-26)
impurity   simulate curvature-coupled impurities from a noisy sphere (Sec. 5)
plot       draw a stored shape: a ``relax --out`` file, one point of a phase dataset
           (``results/rod_phase.nc``: ``--v``, ``--ell``, ``--init``;
           ``results/ring_phase.nc``: ``--v``, ``--r``, ``--init``; the nearest grid values
           are taken and named) or one frame of an impurity run (``--time``), as the
           meridian coloured by the mean curvature (by phi for an impurity run) beside the
           surface of revolution, into ``--out F.png`` or ``F.pdf``
info       what a result file holds: its kind, dims, grid ranges, every attribute, the
           status counts and every variable with its units
boundaries ``boundaries ring``: the phase boundaries of the ring at one reduced volume,
           located on the whole branches (r_c, the folds, the zeros of the force, the
           stability changes; :mod:`vesicle.filaments.phase_boundaries`)
branch     ``branch ring``: the special points along one whole branch (``--out`` stores
           the branch as netCDF)
curves     ``curves rod|ring``: the boundaries of Fig. 2b or 3c as curves in v, traced by
           two-parameter continuation from one located point each
           (:mod:`vesicle.pipeline.traced_boundaries`; ``--out`` stores them as netCDF)
sweep      ``sweep rod|ring``: the grid dataset of several v (and c0), read from one
           branch computation per v, into ``--out`` (:mod:`vesicle.pipeline.sweep`)
located-boundaries
           the phase boundaries located at several v, into ``--out``
           (:mod:`vesicle.pipeline.located_boundaries`)

The computations run with one BLAS/OpenMP thread unless ``VESICLE_THREADS`` says otherwise
(:mod:`vesicle.numerics.threads`).  Bad input prints one line naming the flag as typed (``--rod``,
``--ring``, ``--v``, ``--n``, ...) and its valid range, and exits with status 2: the flags
are checked in :mod:`vesicle.cli.checks` before any computation, and a
:class:`~vesicle.errors.ParameterError` the library raises later is reported under the flag
its parameter came from.

This module holds the parser of all subcommands (each added by the module that runs it:
:mod:`vesicle.cli.relax` relax and limits, :mod:`vesicle.cli.impurities` stability and
impurity, :mod:`vesicle.cli.show` plot and info, :mod:`vesicle.cli.filaments` boundaries,
branch and curves, :mod:`vesicle.cli.sweeps` sweep and located-boundaries), the dispatch
from a subcommand to its checks and its function, and the
printing of a result (one JSON object with ``--json``).  The command line only parses,
checks and calls: the computations are in the library, the drawing and the summaries in
:mod:`vesicle.viewer`.
"""

from __future__ import annotations

import argparse
import json
import sys

from vesicle.cli import filaments, impurities, relax, show, sweeps
from vesicle.cli.checks import CHECKS, error_line
from vesicle.errors import ParameterError
from vesicle.model.datasets import jsonable
from vesicle.numerics.threads import limits

__all__ = ["HANDLERS", "build_parser", "main"]

#: the function that runs each subcommand
HANDLERS = {
    "relax": relax.relax,
    "limits": relax.limits,
    "stability": impurities.stability,
    "impurity": impurities.impurity,
    "plot": show.plot,
    "info": show.info,
    "boundaries": filaments.boundaries,
    "branch": filaments.branch,
    "curves": filaments.curves,
    "sweep": sweeps.sweep,
    "located-boundaries": sweeps.located_boundaries,
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``vesicle`` and its subcommands (in the order of ``vesicle --help``)."""
    p = _Parser(
        prog="vesicle",
        description=(
            "Shapes of axisymmetric lipid vesicles that hold filaments or carry impurities, "
            "by the dissipative dynamics of Shibuya, Saito and Hyuga (2000). Units: lengths "
            "in R0 (area 4 pi R0^2), energy in 8 pi kappa, pressure P R0^3/kappa, force "
            "F R0/(4 pi kappa)."
        ),
    )
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    relax.add_parsers(sub)
    impurities.add_parsers(sub)
    show.add_parsers(sub)
    filaments.add_parsers(sub)
    sweeps.add_parsers(sub)
    return p


def _print_rows(rows) -> None:
    for row in rows:
        print("    " + ", ".join(f"{k} {_fmt(v)}" for k, v in row.items()))


def _fmt(v) -> str:
    return f"{v:.10g}" if isinstance(v, float) else str(v)


def _print_human(command: str, out) -> None:
    """``out`` of ``command`` as lines of names and values (no ``--json``)."""
    if command == "curves":
        for name, row in out.items():
            if name == "metadata":
                continue
            pairs = ", ".join(f"({v:.4g}, {x:.8g})" for v, x in zip(row["v"], row["location"]))
            print(f"{name} [{row['method']}]: {pairs or 'not traced'}")
        return
    if command in ("boundaries", "branch"):
        for k, v in out.items():
            if isinstance(v, dict):
                for name, rows in v.items():
                    print(f"{k} ({name}):")
                    _print_rows(rows)
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                print(f"{k}:")
                _print_rows(v)
            else:
                print(f"{k:>26s}  {_fmt(v)}")
        return
    if command == "stability":
        from vesicle.impurities.linear_theory import format_table

        print(format_table(out))
        return
    for k, v in out.items():
        if isinstance(v, float):
            print(f"{k:>20s}  {v:.10g}")
        else:
            print(f"{k:>20s}  {v}")


def main(argv=None) -> int:
    """Run ``vesicle`` on ``argv`` (default the command line); the exit status (2: bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    try:
        CHECKS.get(args.command, lambda _: None)(args)
        with limits():
            out = HANDLERS[args.command](args)
    except ParameterError as exc:
        message = error_line(args.command, args, exc)
        print(f"vesicle {args.command}: error: {message}", file=sys.stderr)
        return 2
    if isinstance(out, str):
        print(out)
    elif getattr(args, "json", False):
        print(json.dumps(jsonable(out)))
    else:
        _print_human(args.command, out)
    return 0

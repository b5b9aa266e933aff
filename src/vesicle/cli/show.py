"""The ``plot`` and ``info`` subcommands: what a stored result file shows and holds.

``plot`` draws one shape of a file (a ``relax --out`` file, one point of a phase dataset,
one frame of an impurity run) as the meridian coloured by the mean curvature beside the
surface of revolution; ``info`` prints the file's kind, dims, grid ranges, status counts
and provenance.  Both only parse and call: the drawing and the summaries are in
:mod:`vesicle.viewer`.  The flags are checked in :mod:`vesicle.cli.checks`.
"""

from __future__ import annotations

from vesicle.cli.checks import integer, number

__all__ = ["add_parsers", "info", "plot"]


def add_parsers(sub) -> None:
    """The ``plot`` and ``info`` subparsers of ``sub``."""
    _add_plot_parser(sub)
    _add_info_parser(sub)


def _add_plot_parser(sub) -> None:
    pl = sub.add_parser(
        "plot",
        help="draw a stored shape (relax --out file, phase dataset point, impurity run)",
        description=(
            "Draw one shape of FILE.nc: the meridian coloured by the mean curvature H (by "
            "phi for an impurity run) beside the surface of revolution in 3-D, with the "
            "energy, the force and the status in the title. FILE is a 'vesicle relax --out' "
            "file, a phase dataset (results/rod_phase.nc: select with --v, --ell, --init; "
            "results/ring_phase.nc: --v, --r, --init; --c0 where the dataset holds several "
            "spontaneous curvatures; the nearest grid values are taken and printed) or an "
            "impurity run ('vesicle impurity --out': --time)."
        ),
    )
    pl.add_argument("file", metavar="FILE.nc", help="the result file")
    pl.add_argument(
        "--out", required=True, metavar="F.png|F.pdf", help="image to write (.png or .pdf)"
    )
    pl.add_argument(
        "--v",
        type=number("--v"),
        default=None,
        metavar="V",
        help="phase dataset: reduced volume (the nearest grid value is taken)",
    )
    pl.add_argument(
        "--ell",
        type=number("--ell"),
        default=None,
        metavar="ELL",
        help="rod phase dataset: rod length (nearest grid value)",
    )
    pl.add_argument(
        "--r",
        type=number("--r"),
        default=None,
        metavar="R",
        help="ring phase dataset: ring radius (nearest grid value)",
    )
    pl.add_argument(
        "--init",
        default=None,
        help="phase dataset: the branch (symmetric/asymmetric, prolate/oblate; default the "
        "lowest-energy converged state at the point)",
    )
    pl.add_argument(
        "--time",
        type=number("--time"),
        default=None,
        metavar="T",
        help="impurity run: time of the frame (default the last frame)",
    )
    pl.add_argument(
        "--c0",
        type=number("--c0"),
        default=None,
        metavar="C0",
        help="phase dataset of several spontaneous curvatures: the c0 (nearest in the file)",
    )
    pl.add_argument(
        "--dpi", type=integer("--dpi"), default=150, help="PNG resolution (default 150)"
    )


def _add_info_parser(sub) -> None:
    info = sub.add_parser(
        "info",
        help="what a result file holds",
        description="Print the kind of FILE.nc, its dims, grid ranges, status counts and "
        "provenance attributes in a few lines.",
    )
    info.add_argument("file", metavar="FILE.nc", help="the result file")


def plot(args) -> str:
    """``vesicle plot``: one stored shape drawn into --out; the lines printed."""
    from vesicle import viewer

    path, shape = viewer.plot_file(
        args.file,
        args.out,
        dpi=args.dpi,
        v=args.v,
        ell=args.ell,
        r=args.r,
        init=args.init,
        time=args.time,
        c0=args.c0,
    )
    lines = [f"{shape.kind}: {shape.label}" if shape.point else shape.kind]
    lines += [f"  took {note}" for note in shape.notes]
    lines.append(f"wrote {path}")
    return "\n".join(lines)


def info(args) -> str:
    """``vesicle info``: what a result file holds, in a few lines."""
    from vesicle import viewer

    return viewer.describe(viewer.open_result(args.file), name=str(args.file))

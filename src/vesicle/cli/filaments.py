"""The filament subcommands ``boundaries``, ``branch`` and ``curves``: whole branches of the
rod and the ring by continuation, and the phase boundaries of Figs. 2b and 3c.

``boundaries FAMILY`` locates the phase boundaries at one reduced volume on the whole
branches (r_c, the folds, the zeros of the force, the stability changes;
:mod:`vesicle.filaments.phase_boundaries`), ``branch FAMILY`` the special points along one
branch (``--out`` stores the branch as netCDF), ``curves FAMILY`` traces the boundaries as
curves in v by two-parameter continuation from one located point each
(:mod:`vesicle.pipeline.traced_boundaries`).  The flags are checked in
:mod:`vesicle.cli.checks`.
"""

from __future__ import annotations

from vesicle.cli.checks import BRANCH_INITS, integer, number
from vesicle.pipeline.families import FILAMENTS

__all__ = ["add_parsers", "boundaries", "branch", "curves"]


def add_parsers(sub) -> None:
    """The ``boundaries``, ``branch`` and ``curves`` subparsers of ``sub``."""
    _add_branch_parsers(sub)
    _add_curves_parser(sub)


def _branch_flags(default_tol: float) -> dict:
    """The flags ``boundaries`` and ``branch`` share: --v, --c0, --n, --tol, --max-wall."""
    return {
        "--v": {
            "type": number("--v"),
            "default": None,
            "metavar": "V",
            "help": "reduced volume in (0, 1] (required but with boundaries rod --pressure)",
        },
        "--c0": {
            "type": number("--c0"),
            "default": 0.0,
            "metavar": "C0",
            "help": "spontaneous curvature C0 R0 (default 0)",
        },
        "--n": {
            "type": integer("--n"),
            "default": 120,
            "help": "grid intervals, even (default 120)",
        },
        "--tol": {
            "type": number("--tol"),
            "default": default_tol,
            "help": f"steady-state tolerance on max |v_n| (default {default_tol:g})",
        },
        "--max-wall": {
            "type": number("--max-wall"),
            "default": 1800.0,
            "help": "wall-time budget per branch in seconds (default 1800)",
        },
    }


def _add_branch_parsers(sub) -> None:
    """The ``boundaries`` and ``branch`` subcommands (whole branches by continuation)."""
    from vesicle.solvers.integrators import DEFAULT_TOL

    common = _branch_flags(DEFAULT_TOL)
    bd = sub.add_parser(
        "boundaries",
        help="phase boundaries located on whole branches (ring, rod)",
        description=(
            "ring: follow the prolate and oblate ring branches at reduced volume V through "
            "their folds (pseudo-arclength continuation in r) and print r_c (equal "
            "energies, by root finding), the folds, the zeros of the ring force and the r "
            "where the largest growth rate of each mirror sector crosses zero, each located "
            "to 1e-8 in r at the given N.  rod: follow the symmetric rod branch in ell and "
            "the one-tube branch switched onto at its branch point, and print ell_free, "
            "ell_protrusion, ell_branch_point, ell_energy_crossing, ell_metastable_end and "
            "the stability changes, each located to 1e-7 in ell at the given N."
        ),
    )
    br = sub.add_parser(
        "branch",
        help="special points along one whole branch (ring, rod)",
        description=(
            "Follow one ring or rod branch at reduced volume V through its folds and print "
            "its special points: folds, zeros of the growth rates and of the force, the "
            "ends and why the branch ends there."
        ),
    )
    for cmd in (bd, br):
        cmd.add_argument("family", choices=FILAMENTS, help="the filament: rod or ring")
        for flag, kw in common.items():
            cmd.add_argument(flag, **kw)
        cmd.add_argument("--json", action="store_true", help="print one JSON object")
        cmd.add_argument(
            "--ring-model",
            default=None,
            metavar="MODEL",
            help="ring: pinned (default), area or sliding (vesicle.model.ring_models)",
        )
    bd.add_argument(
        "--pressure",
        type=number("--pressure"),
        default=None,
        metavar="P",
        help="rod only, instead of --v: fixed area and pressure p = P R0^3/kappa (Fig. 1: "
        "-80); prints ell_force_max, force_max and the stability changes",
    )
    br.add_argument(
        "--init",
        default=None,
        help="the branch: prolate or oblate (ring, default prolate), symmetric or "
        "asymmetric (rod, default symmetric)",
    )
    br.add_argument(
        "--out",
        default=None,
        metavar="F.nc",
        help="also write the branch file (every state of the branch, its special points) as netCDF",
    )


def _add_curves_parser(sub) -> None:
    """The ``curves`` subcommand (boundaries as curves in v)."""
    cv = sub.add_parser(
        "curves",
        help="phase boundaries as curves in v, by two-parameter continuation (ring, rod)",
        description=(
            "Trace the boundaries of Fig. 2b (rod, in (v, ell)) or Fig. 3c (ring, in (v, r)) "
            "over [--v-min, --v-max]: each is started from its special point in the family's "
            "branch file at --v-start (the point vesicle boundaries reports there; the file "
            "from --branches, or computed) and followed in v by two-parameter "
            "continuation (folds and branch points by minimally augmented systems, force "
            "zeros and pole contact as conditions, energy crossings as two-state systems), "
            "every v of --grid (default the paper grid 0.5, 0.525, ..., 0.95) in the range "
            "solved exactly. "
            "Prints {boundary: {v: [...], location: [...], ...}, metadata: {...}}."
        ),
    )
    cv.add_argument("family", choices=("ring", "rod"), help="the filament: ring or rod")
    cv.add_argument("--n", type=integer("--n"), default=120, help="grid intervals N (default 120)")
    cv.add_argument("--v-min", type=number("--v-min"), default=0.5, help="default 0.5")
    cv.add_argument("--v-max", type=number("--v-max"), default=0.95, help="default 0.95")
    cv.add_argument(
        "--v-start",
        type=number("--v-start"),
        default=0.7,
        help="reduced volume of the located start points (default 0.7)",
    )
    cv.add_argument(
        "--tol",
        type=number("--tol"),
        default=1e-8,
        help="steady-state tolerance on max |v_n| (default 1e-8)",
    )
    cv.add_argument(
        "--max-wall",
        type=number("--max-wall"),
        default=1800.0,
        help="wall-time budget per system in seconds (default 1800)",
    )
    cv.add_argument(
        "--grid",
        type=number("--grid"),
        nargs="+",
        default=None,
        metavar="V",
        help="reduced volumes at which the curves are solved exactly (default the paper grid)",
    )
    cv.add_argument(
        "--branches",
        nargs="+",
        default=None,
        metavar="F.nc",
        help="branch files of the family at --n and --tol to start from (and to fall back on), "
        "e.g. the workflow's results/branches/<family>/N<n>/v~<v>.nc; a v not given is "
        "computed",
    )
    cv.add_argument("--json", action="store_true", help="print one JSON object")
    cv.add_argument("--out", default=None, metavar="F.nc", help="also write the curves as netCDF")


def boundaries(args) -> dict:
    """``vesicle boundaries``: the phase boundaries located on the whole branches at --v."""
    from vesicle.filaments.phase_boundaries import ring_boundaries, rod_boundaries

    kw = {"tol": args.tol, "max_wall": args.max_wall, "c0": args.c0}
    if args.family == "rod":
        return rod_boundaries(args.v, args.n, pressure=args.pressure, **kw)
    return ring_boundaries(
        args.v, args.n, ring_model=args.ring_model or "pinned", asymmetric=True, **kw
    )


def branch(args) -> dict:
    """``vesicle branch``: the special points along one whole branch (and its file)."""
    from vesicle.filaments.phase_boundaries import branch_report, rod_branch_report

    init = args.init or BRANCH_INITS[args.family][0]
    kw = {"tol": args.tol, "max_wall": args.max_wall, "c0": args.c0}
    if args.family == "rod":
        out, ds = rod_branch_report(args.v, init, args.n, **kw)
    else:
        out, ds = branch_report(args.v, init, args.n, ring_model=args.ring_model or "pinned", **kw)
    if args.out:
        from vesicle.model.datasets import write_netcdf

        write_netcdf(ds, args.out)
        out["out"] = args.out
    return out


def curves(args) -> dict:
    """``vesicle curves``: the boundaries traced as curves in v (and their file)."""
    from vesicle.pipeline.traced_boundaries import read_branch_files, to_json, traced_boundaries

    ds = traced_boundaries(
        args.family,
        (args.v_min, args.v_max),
        args.n,
        args.tol,
        v_start=args.v_start,
        max_wall=args.max_wall,
        grid=args.grid,
        branches=read_branch_files(args.branches or ()),
    )
    out = to_json(ds)
    if args.out:
        from vesicle.model.datasets import write_netcdf

        write_netcdf(ds, args.out)
        out["metadata"]["out"] = args.out
    return out

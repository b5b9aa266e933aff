"""The ``vesicle`` command line.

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
info       what a result file holds: its kind, dims, grid ranges, status counts and
           provenance, in a few lines
boundaries ``boundaries ring``: the phase boundaries of the ring at one reduced volume,
           located on the whole branches (r_c, the folds, the zeros of the force, the
           stability changes; :mod:`vesicle.filaments.phase_boundaries`)
branch     ``branch ring``: the special points along one whole branch (``--out`` stores
           the branch as netCDF)
curves     ``curves rod|ring``: the boundaries of Fig. 2b or 3c as curves in v, traced by
           two-parameter continuation from one located point each
           (:mod:`vesicle.pipeline.traced_boundaries`; ``--out`` stores them as netCDF)

The computations run with one BLAS/OpenMP thread unless ``VESICLE_THREADS`` says otherwise
(:mod:`vesicle.numerics.threads`).  Bad input prints one line naming the flag as typed (``--rod``,
``--ring``, ``--v``, ``--n``, ...) and its valid range, and exits with status 2.  Where the
range depends on another flag the line gives it for that value: the ring radius at
``--v V`` must lie between r_min(V) and r_max(V), the radii of the two-spherical-caps limit
(:func:`vesicle.model.limits.ring_limits`), and a rod at ``--v 1`` must not be longer than 2, the
pole distance of the unit sphere (:func:`vesicle.model.limits.rod_feasibility`).  The flags are
checked here before any computation; a :class:`~vesicle.errors.ParameterError` the library
raises later is reported under the flag its parameter came from.  This module only parses,
checks and calls: the drawing and the summaries are in :mod:`vesicle.viewer`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from vesicle.errors import ParameterError
from vesicle.model.datasets import jsonable
from vesicle.numerics.threads import limits
from vesicle.pipeline.config import C0_MAX
from vesicle.pipeline.families import FAMILIES, FILAMENTS


def _float(name):
    def conv(text):
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {text!r}")
        return x

    return conv


def _int(name):
    def conv(text):
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None

    return conv


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


# --------------------------------------------------------------------------- flag checks

#: the grid intervals a run accepts (vesicle.model.shapes.check_n)
_N_RANGE = (16, 20000)
#: the longest rod a problem accepts (vesicle.model.dynamics.Problem)
_ROD_MAX = 100.0
#: the spontaneous curvature a problem accepts (vesicle.model.dynamics.Problem;
# vesicle.pipeline.config)
_C0_MAX = C0_MAX


def _interval(lo, hi, lo_open: bool, hi_open: bool) -> str:
    left = "(" if lo_open or lo is None else "["
    right = ")" if hi_open or hi is None else "]"
    low = "-inf" if lo is None else f"{lo:.6g}"
    high = "inf" if hi is None else f"{hi:.6g}"
    return f"{left}{low}, {high}{right}"


def _within(flag, value, lo=None, hi=None, *, lo_open=False, hi_open=False, note="") -> None:
    """Refuse ``value`` of ``flag`` outside the interval; the message names both."""
    if value is None:
        return
    above = lo is None or value > lo or (not lo_open and value == lo)
    below = hi is None or value < hi or (not hi_open and value == hi)
    if not (above and below):
        raise ParameterError(
            flag, value, f"must lie in {_interval(lo, hi, lo_open, hi_open)}{note}"
        )


def _int_within(flag, value, lo, hi=None, *, even=False, note="") -> None:
    """Refuse an integer ``value`` of ``flag`` outside [lo, hi] (or odd, if ``even``)."""
    if value is None:
        return
    if value < lo or (hi is not None and value > hi) or (even and value % 2):
        kind = "an even integer" if even else "an integer"
        span = f"in [{lo}, {hi}]" if hi is not None else f">= {lo}"
        raise ParameterError(flag, value, f"must be {kind} {span}{note}")


def _check_ring(args) -> None:
    """The ring radius against the geometric limits at the given --v."""
    from vesicle.model.limits import V_TWO_SPHERES, ring_limits

    if args.v is None:
        raise ParameterError(
            "--ring",
            args.ring,
            "needs --v: the ring is solved at fixed area and volume, not with --pressure",
        )
    r_min, r_max = ring_limits(args.v)
    if r_min > 0.0:
        note = (
            f" at --v {args.v:g}: [r_min(v), r_max(v)], the ring radii of the "
            "two-spherical-caps limit"
        )
    else:
        note = (
            f" at --v {args.v:g}: r_max(v) = {r_max:.6g} is the ring radius of the "
            f"two-spherical-caps limit (no lower limit for v <= 1/sqrt(2) = {V_TWO_SPHERES:.4f})"
        )
    _within("--ring", args.ring, r_min, r_max, lo_open=r_min == 0.0, note=note)
    if args.init is not None and args.init not in ("prolate", "oblate", "asymmetric"):
        raise ParameterError(
            "--init",
            args.init,
            "must be prolate or oblate with --ring (the two ring branches), or asymmetric "
            "(the lowest state reached off the mirror symmetry from both)",
        )
    if args.init == "asymmetric" and args.method != "fast":
        raise ParameterError("--method", args.method, "must be fast with --init asymmetric")


def _check_rod(args) -> None:
    """The rod length against the geometric limit at the given --v (longer than 2 at
    v = 1; :func:`vesicle.model.limits.rod_feasibility`)."""
    from vesicle.model.limits import rod_feasibility, rod_length_max

    reason = rod_feasibility(args.v, args.rod)
    if reason:
        raise ParameterError(
            "--rod", args.rod, f"must be <= {rod_length_max(args.v):g} at --v {args.v:g}: {reason}"
        )


def _check_ring_model(args, family: str | None = "ring") -> None:
    """--ring-model: one of the ring's models, and only where there is a ring."""
    from vesicle.model.ring_models import MODELS

    model = getattr(args, "ring_model", None)
    if model is None:
        return
    if model not in MODELS:
        raise ParameterError("--ring-model", model, f"must be one of {', '.join(MODELS)}")
    if family != "ring":
        raise ParameterError("--ring-model", model, "applies to a ring only (--ring, or ring)")


def _check_relax(args) -> None:
    if args.v is not None:
        _within("--v", args.v, 0.0, 1.0, lo_open=True, note=" (reduced volume V/(4 pi R0^3/3))")
        if args.tension is not None:
            raise ParameterError("--tension", args.tension, "may only be given with --pressure")
    _within("--c0", args.c0, -_C0_MAX, _C0_MAX)
    _within("--init-v", args.init_v, 0.0, 1.0, lo_open=True, note=" (reduced volume of the start)")
    _int_within("--n", args.n, *_N_RANGE, even=True, note=" (a node sits on the equator)")
    _within("--tol", args.tol, 0.0, 1.0, lo_open=True)
    _within("--max-wall", args.max_wall, 0.0, None, lo_open=True, note=" (seconds)")
    _within("--rod", args.rod, 0.0, _ROD_MAX, lo_open=True, note=" (rod length ell, in R0)")
    if args.rod is not None and args.v is not None:
        _check_rod(args)
    _check_ring_model(args, "ring" if args.ring is not None else None)
    if args.ring is not None:
        _check_ring(args)


def _check_limits(args) -> None:
    _within("--v", args.v, 0.0, 1.0, lo_open=True, note=" (reduced volume V/(4 pi R0^3/3))")


def _check_stability(args) -> None:
    _within("--b", args.b, 0.0, None, lo_open=True)
    _within("--d", args.d, 0.0, None, lo_open=True)
    _int_within("--l-max", args.l_max, 1)


def _check_impurity(args) -> None:
    _within("--b", args.b, 0.0, None, lo_open=True)
    _within("--a4", args.a4, 0.0, None)
    _within("--d", args.d, 0.0, None, lo_open=True)
    _within("--c0", args.c0, -_C0_MAX, _C0_MAX)
    _int_within("--n", args.n, *_N_RANGE, even=True, note=" (a node sits on the equator)")
    _within("--t-end", args.t_end, 0.0, None, lo_open=True)
    _int_within("--seed", args.seed, 0)
    _int_within("--l-noise", args.l_noise, 1, 400)
    _within("--amplitude", args.amplitude, 0.0, 0.5)
    _int_within("--n-frames", args.n_frames, 2, 100000)
    _within("--rtol", args.rtol, 0.0, 1.0, lo_open=True, hi_open=True)


def _check_plot(args) -> None:
    _int_within("--dpi", args.dpi, 20, 1200)


def _check_continuation(args) -> None:
    pressure = getattr(args, "pressure", None)
    if pressure is not None:
        if args.family != "rod":
            raise ParameterError(
                "--pressure", pressure, "only with rod (the ring is solved at fixed volume)"
            )
        if args.v is not None:
            raise ParameterError("--pressure", pressure, "give either --v or --pressure")
    elif args.v is None:
        raise ParameterError("--v", None, "a reduced volume in (0, 1] (or --pressure for rod)")
    _within("--v", args.v, 0.0, 1.0, lo_open=True, note=" (reduced volume V/(4 pi R0^3/3))")
    _within("--c0", args.c0, -_C0_MAX, _C0_MAX)
    _int_within("--n", args.n, *_N_RANGE, even=True, note=" (a node sits on the equator)")
    _within("--tol", args.tol, 0.0, 1.0, lo_open=True)
    _within("--max-wall", args.max_wall, 0.0, None, lo_open=True, note=" (seconds)")
    _check_ring_model(args, args.family)
    init = getattr(args, "init", None)
    if init is not None:
        inits = _BRANCH_INITS[args.family]
        if init not in inits:
            raise ParameterError(
                "--init", init, f"must be {' or '.join(inits)} for the {args.family} branches"
            )


#: the branches ``vesicle branch FAMILY --init`` accepts (the first is the default)
_BRANCH_INITS = {name: FAMILIES[name].default_inits for name in FILAMENTS}


def _check_curves(args) -> None:
    _int_within("--n", args.n, *_N_RANGE, even=True, note=" (a node sits on the equator)")
    _within("--v-min", args.v_min, 0.0, 1.0, lo_open=True, note=" (reduced volume)")
    _within("--v-max", args.v_max, 0.0, 1.0, lo_open=True, note=" (reduced volume)")
    if args.v_max <= args.v_min:
        raise ParameterError("--v-max", args.v_max, f"must exceed --v-min = {args.v_min:g}")
    _within(
        "--v-start",
        args.v_start,
        args.v_min,
        args.v_max,
        note=" (the start volume lies in [--v-min, --v-max])",
    )
    _within("--tol", args.tol, 0.0, 1.0, lo_open=True)
    _within("--max-wall", args.max_wall, 0.0, None, lo_open=True, note=" (seconds)")
    for v in args.grid or ():
        _within("--grid", v, 0.0, 1.0, lo_open=True, note=" (reduced volumes)")
    for path in args.branches or ():
        if not Path(path).is_file():
            raise ParameterError("--branches", path, "must be an existing branch file (netCDF)")


_CHECKS = {
    "relax": _check_relax,
    "limits": _check_limits,
    "stability": _check_stability,
    "impurity": _check_impurity,
    "plot": _check_plot,
    "boundaries": _check_continuation,
    "branch": _check_continuation,
    "curves": _check_curves,
}

#: the flags a library parameter name can come from, per subcommand (several: the one
#: whose value matches is taken)
_FLAGS = {
    "relax": {
        "v": ("--v", "--init-v"),
        "init_v": ("--init-v",),
        "ell": ("--rod",),
        "rod": ("--rod",),
        "r": ("--ring",),
        "ring": ("--ring",),
        "N": ("--n",),
        "n": ("--n",),
        "tol": ("--tol",),
        "max_wall": ("--max-wall",),
        "c0": ("--c0",),
        "pressure": ("--pressure",),
        "tension": ("--tension",),
        "mode": ("--pressure",),
        "init": ("--init",),
        "method": ("--method",),
        "ring_model": ("--ring-model",),
    },
    "limits": {"v": ("--v",)},
    "stability": {
        **{k: (f"--{k}",) for k in ("b", "a2", "a4", "lam", "d", "c0", "p")},
        "l": ("--l-max",),
        "l_max": ("--l-max",),
    },
    "impurity": {
        **{k: (f"--{k}",) for k in ("b", "a2", "a4", "lam", "d", "c0", "p", "seed", "rtol")},
        "N": ("--n",),
        "n": ("--n",),
        "t_end": ("--t-end",),
        "l_noise": ("--l-noise",),
        "amplitude": ("--amplitude",),
        "n_frames": ("--n-frames",),
    },
    "plot": {k: (f"--{k}",) for k in ("v", "ell", "r", "init", "time", "out", "c0")},
    "boundaries": {
        "v": ("--v",),
        "pressure": ("--pressure",),
        "N": ("--n",),
        "n": ("--n",),
        "tol": ("--tol",),
        "max_wall": ("--max-wall",),
        "ring_model": ("--ring-model",),
    },
    "branch": {
        "v": ("--v",),
        "c0": ("--c0",),
        "N": ("--n",),
        "n": ("--n",),
        "tol": ("--tol",),
        "max_wall": ("--max-wall",),
        "init": ("--init",),
        "ring_model": ("--ring-model",),
    },
    "curves": {
        "v_min": ("--v-min",),
        "v_max": ("--v-max",),
        "v_start": ("--v-start",),
        "N": ("--n",),
        "n": ("--n",),
        "tol": ("--tol",),
        "max_wall": ("--max-wall",),
        "branches": ("--branches",),
        "grid": ("--grid",),
    },
}


def _as_flag(command: str, args, exc: ParameterError) -> ParameterError:
    """``exc`` renamed to the flag its parameter came from (unchanged if none)."""
    flags = _FLAGS.get(command, {}).get(exc.name)
    if not flags:
        return exc
    flag = flags[0]
    for candidate in flags:
        given = getattr(args, candidate.lstrip("-").replace("-", "_"), None)
        if given is not None and given == exc.value:
            flag = candidate
            break
    return ParameterError(flag, exc.value, exc.valid)


def _message(command: str, args, exc: ParameterError) -> str:
    """The line printed for ``exc``: the flag, the value given and the valid range."""
    exc = _as_flag(command, args, exc)
    if exc.value is None:  # a selection the file needs and the command line left out
        return f"{exc.name} must be given: {exc.valid}"
    return str(exc)


def build_parser() -> argparse.ArgumentParser:
    from vesicle.model.shapes import INIT_NAMES
    from vesicle.solvers.integrators import DEFAULT_TOL, METHODS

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

    r = sub.add_parser(
        "relax",
        help="relax one vesicle to equilibrium",
        description=(
            "Relax a vesicle at fixed area and volume (--v) or fixed area and pressure "
            "(--pressure), optionally holding a rod (--rod) or a ring (--ring)."
        ),
    )
    g = r.add_mutually_exclusive_group(required=True)
    g.add_argument(
        "--v",
        type=_float("--v"),
        metavar="V",
        help="reduced volume in (0, 1]: fixed area 4 pi and volume 4 pi V/3",
    )
    g.add_argument(
        "--pressure",
        type=_float("--pressure"),
        metavar="P",
        help="pressure p = P R0^3/kappa at fixed area 4 pi (tension a multiplier)",
    )
    r.add_argument(
        "--tension",
        type=_float("--tension"),
        metavar="SIGMA",
        default=None,
        help="with --pressure: also fix the tension sigma R0^2/kappa (area free)",
    )
    r.add_argument(
        "--c0",
        type=_float("--c0"),
        default=0.0,
        metavar="C0",
        help="spontaneous curvature C0 R0 (default 0)",
    )
    r.add_argument(
        "--init",
        choices=INIT_NAMES,
        default=None,
        help="start: sphere, prolate or oblate spheroid of the target v, or a "
        "mirror-asymmetric pear (default: prolate for --v, sphere for --pressure); with "
        "--ring: the prolate or oblate branch, or asymmetric: the lowest state reached "
        "off the mirror symmetry from both, each kicked along its least stable "
        "antisymmetric mode",
    )
    r.add_argument(
        "--init-v",
        type=_float("--init-v"),
        default=None,
        metavar="V0",
        help="reduced volume of the start shape (default: --v, or 0.9 with --pressure)",
    )
    r.add_argument(
        "--n",
        type=_int("--n"),
        default=120,
        metavar="N",
        help="number of grid intervals from pole to pole (even, >= 16; default 120)",
    )
    r.add_argument(
        "--method",
        choices=METHODS,
        default="fast",
        help="integrator: the paper's explicit scheme or the fast implicit/Newton "
        "one (default fast)",
    )
    r.add_argument(
        "--tol",
        type=_float("--tol"),
        default=DEFAULT_TOL,
        help=f"steady-state tolerance on max |v_n| (default {DEFAULT_TOL:g})",
    )
    r.add_argument(
        "--max-wall",
        type=_float("--max-wall"),
        default=600.0,
        metavar="SECONDS",
        help="wall-time budget of the solve (default 600 s)",
    )
    f = r.add_mutually_exclusive_group()
    f.add_argument(
        "--rod",
        type=_float("--rod"),
        metavar="ELL",
        default=None,
        help="rod length ell in (0, 100]: the poles are pushed apart until they are ell apart",
    )
    f.add_argument(
        "--ring",
        type=_float("--ring"),
        metavar="R",
        default=None,
        help="ring radius r held at the equator, with --v: between r_min(v) and r_max(v) "
        "(vesicle limits --v V)",
    )
    r.add_argument(
        "--ring-model",
        default=None,
        metavar="MODEL",
        help="with --ring: how the ring holds the membrane: pinned (at mid-arclength, the "
        "default), area (on the parallel that halves the area) or sliding (on the parallel "
        "the energy prefers)",
    )
    r.add_argument(
        "--out",
        metavar="FILE.nc",
        default=None,
        help="write the result (contour and scalars) as netCDF",
    )
    r.add_argument("--json", action="store_true", help="print one JSON object")

    lim = sub.add_parser(
        "limits",
        help="geometric limits at a reduced volume",
        description=(
            "Ring radii allowed by area and volume (two spherical caps, Sec. 4), the longest "
            "rod a vesicle can hold (2 at V = 1, no limit below: rod_ell_max) and the "
            "length of the cylinder with hemispherical caps (Sec. 3) at reduced volume V."
        ),
    )
    lim.add_argument(
        "--v", type=_float("--v"), required=True, metavar="V", help="reduced volume in (0, 1]"
    )
    lim.add_argument("--json", action="store_true", help="print one JSON object")

    st = sub.add_parser(
        "stability",
        help="linear stability of the sphere with impurities (Eqs. 24-26)",
        description="Growth rates beta+-(l) of Eq. 26, the most unstable mode and the "
        "critical coupling, for the dimensionless parameters of Eq. 23.",
    )
    st.add_argument("--b", type=_float("--b"), required=True, help="gradient coefficient b > 0")
    st.add_argument("--a2", type=_float("--a2"), required=True, help="quadratic coefficient a2")
    st.add_argument(
        "--a4",
        type=_float("--a4"),
        default=1.0,
        help="quartic coefficient a4 (no effect at linear order; default 1)",
    )
    st.add_argument("--lam", type=_float("--lam"), required=True, help="curvature coupling lambda")
    st.add_argument("--d", type=_float("--d"), default=1.0, help="mobility d > 0 (default 1)")
    st.add_argument(
        "--c0", type=_float("--c0"), default=0.0, help="spontaneous curvature (default 0)"
    )
    st.add_argument("--p", type=_float("--p"), default=0.0, help="pressure (default 0)")
    st.add_argument(
        "--l-max", type=_int("--l-max"), default=32, help="largest l in the table (default 32)"
    )
    st.add_argument("--json", action="store_true", help="print one JSON object")

    im = sub.add_parser(
        "impurity",
        help="simulate curvature-coupled impurities (Sec. 5)",
        description="Evolve a sphere with random Legendre amplitudes of phi (Eqs. 19, 22) at "
        "fixed area and pressure, and store the run with time as a dimension.",
    )
    im.add_argument("--b", type=_float("--b"), default=0.1, help="b > 0 (default 0.1)")
    im.add_argument("--a2", type=_float("--a2"), default=1.0, help="a2 (default 1)")
    im.add_argument("--a4", type=_float("--a4"), default=1.0, help="a4 >= 0 (default 1)")
    im.add_argument("--lam", type=_float("--lam"), default=3.0, help="lambda (default 3)")
    im.add_argument("--d", type=_float("--d"), default=1.0, help="d > 0 (default 1)")
    im.add_argument("--c0", type=_float("--c0"), default=0.0, help="c0 (default 0)")
    im.add_argument("--p", type=_float("--p"), default=0.0, help="pressure (default 0)")
    im.add_argument("--n", type=_int("--n"), default=120, help="grid intervals (default 120)")
    im.add_argument("--t-end", type=_float("--t-end"), default=0.05, help="simulated time")
    im.add_argument("--seed", type=_int("--seed"), default=0, help="random seed (default 0)")
    im.add_argument(
        "--l-noise",
        type=_int("--l-noise"),
        default=32,
        help="largest Legendre mode of the initial noise (default 32)",
    )
    im.add_argument(
        "--amplitude",
        type=_float("--amplitude"),
        default=1e-3,
        help="noise amplitudes uniform in [-A, A] (default 1e-3)",
    )
    im.add_argument(
        "--n-frames", type=_int("--n-frames"), default=201, help="stored frames (default 201)"
    )
    im.add_argument(
        "--rtol",
        type=_float("--rtol"),
        default=1e-3,
        help="relative error per step of the adaptive integrator (default 1e-3)",
    )
    im.add_argument("--out", metavar="FILE.nc", default=None, help="write the run as netCDF")
    im.add_argument("--json", action="store_true", help="print one JSON summary")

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
        type=_float("--v"),
        default=None,
        metavar="V",
        help="phase dataset: reduced volume (the nearest grid value is taken)",
    )
    pl.add_argument(
        "--ell",
        type=_float("--ell"),
        default=None,
        metavar="ELL",
        help="rod phase dataset: rod length (nearest grid value)",
    )
    pl.add_argument(
        "--r",
        type=_float("--r"),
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
        type=_float("--time"),
        default=None,
        metavar="T",
        help="impurity run: time of the frame (default the last frame)",
    )
    pl.add_argument(
        "--c0",
        type=_float("--c0"),
        default=None,
        metavar="C0",
        help="phase dataset of several spontaneous curvatures: the c0 (nearest in the file)",
    )
    pl.add_argument("--dpi", type=_int("--dpi"), default=150, help="PNG resolution (default 150)")

    info = sub.add_parser(
        "info",
        help="what a result file holds",
        description="Print the kind of FILE.nc, its dims, grid ranges, status counts and "
        "provenance attributes in a few lines.",
    )
    info.add_argument("file", metavar="FILE.nc", help="the result file")
    _add_continuation_parsers(sub, DEFAULT_TOL)
    return p


def _add_continuation_parsers(sub, default_tol: float) -> None:
    """The ``boundaries`` and ``branch`` subcommands (whole branches by continuation)."""
    common = {
        "--v": {
            "type": _float("--v"),
            "default": None,
            "metavar": "V",
            "help": "reduced volume in (0, 1] (required but with boundaries rod --pressure)",
        },
        "--c0": {
            "type": _float("--c0"),
            "default": 0.0,
            "metavar": "C0",
            "help": "spontaneous curvature C0 R0 (default 0)",
        },
        "--n": {"type": _int("--n"), "default": 120, "help": "grid intervals, even (default 120)"},
        "--tol": {
            "type": _float("--tol"),
            "default": default_tol,
            "help": f"steady-state tolerance on max |v_n| (default {default_tol:g})",
        },
        "--max-wall": {
            "type": _float("--max-wall"),
            "default": 1800.0,
            "help": "wall-time budget per branch in seconds (default 1800)",
        },
    }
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
        type=_float("--pressure"),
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
    cv.add_argument("--n", type=_int("--n"), default=120, help="grid intervals N (default 120)")
    cv.add_argument("--v-min", type=_float("--v-min"), default=0.5, help="default 0.5")
    cv.add_argument("--v-max", type=_float("--v-max"), default=0.95, help="default 0.95")
    cv.add_argument(
        "--v-start",
        type=_float("--v-start"),
        default=0.7,
        help="reduced volume of the located start points (default 0.7)",
    )
    cv.add_argument(
        "--tol",
        type=_float("--tol"),
        default=1e-8,
        help="steady-state tolerance on max |v_n| (default 1e-8)",
    )
    cv.add_argument(
        "--max-wall",
        type=_float("--max-wall"),
        default=1800.0,
        help="wall-time budget per system in seconds (default 1800)",
    )
    cv.add_argument(
        "--grid",
        type=_float("--grid"),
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


def _relax(args) -> dict:
    from vesicle.model.datasets import result_to_dataset, write_netcdf
    from vesicle.model.dynamics import Problem
    from vesicle.model.shapes import check_n, initial_shape
    from vesicle.solvers.integrators import relax

    n = check_n(args.n)
    model = {"ring_model": args.ring_model} if args.ring_model is not None else {}
    if args.v is not None:
        problem = Problem(
            mode="area_volume", v=args.v, c0=args.c0, rod=args.rod, ring=args.ring, **model
        )
        init = args.init or "prolate"
        v0 = args.init_v if args.init_v is not None else args.v
    else:
        mode = "area_pressure" if args.tension is None else "tension_pressure"
        problem = Problem(
            mode=mode,
            pressure=args.pressure,
            tension=args.tension or 0.0,
            c0=args.c0,
            rod=args.rod,
            ring=args.ring,
            **model,
        )
        init = args.init or "sphere"
        v0 = args.init_v if args.init_v is not None else 0.9
    kw = {"tol": args.tol, "max_wall": args.max_wall}
    extra = {}
    if args.rod is not None:
        from vesicle.filaments import rod

        result = rod.relax_rod(problem, init=init, n=n, method=args.method, init_v=v0, **kw)
        f_energy = rod.branch_force_energy(result, tol=args.tol) if result.converged else None
        extra = rod.analyse(result, force_energy=f_energy)
        if result.converged:
            extra["resolution"] = rod.resolution(
                extra["force_multiplier"],
                extra["force_axial"],
                extra["force_axial_spread"],
                extra["force_energy"],
            )
    elif args.ring is not None and init == "asymmetric":
        from vesicle.filaments import ring
        from vesicle.filaments import ring as ring_asymmetric

        result, starts = ring_asymmetric.relax_asymmetric(problem, n, **kw)
        extra = ring.analyse(result)
        extra.update(ring_asymmetric.measures(result.geometry))
        extra["reached_from"] = result.message.rsplit(" ", 1)[-1] if result.converged else None
        extra["starts"] = starts
    elif args.ring is not None:
        from vesicle.filaments import ring

        result = ring.relax_ring(problem, init=init, n=n, method=args.method, init_v=v0, **kw)
        extra = ring.analyse(result)
    else:
        start = initial_shape(init, n, v0)
        result = relax(problem, start, method=args.method, **kw)
    geo = result.geometry
    out = {
        "energy": result.energy,
        "reduced_volume": geo.reduced_volume,
        "area": geo.area,
        "pole_distance": geo.pole_distance,
        "equator_radius": geo.equator_radius,
        "sigma": result.sigma,
        "pressure": result.pressure,
        "converged": result.converged,
        "status": "unresolved" if extra.get("resolution") else result.status,
        "residual": result.residual,
        "steps": result.steps,
        "sim_time": result.sim_time,
        "wall_time": result.wall_time,
        "method": result.method,
        "init": init,
        "N": n,
        **extra,
    }
    if args.out:
        ds = result_to_dataset(result, init=init)
        for k, v in extra.items():
            if isinstance(v, int | float | np.floating | np.integer):
                ds.attrs[f"filament_{k}"] = float(v)
            elif isinstance(v, str):
                ds.attrs[f"filament_{k}"] = v
        write_netcdf(ds, args.out)
        out["out"] = args.out
    return out


def _limits(args) -> dict:
    from vesicle.model.limits import capped_cylinder_ell, ring_limits, rod_length_max

    r_min, r_max = ring_limits(args.v)
    ell_max = rod_length_max(args.v)
    return {
        "v": args.v,
        "ring_r_min": r_min,
        "ring_r_max": r_max,
        "capped_cylinder_ell": capped_cylinder_ell(args.v),
        # the longest rod the vesicle can hold (null in JSON: no limit below v = 1)
        "rod_ell_max": ell_max,
    }


def _stability(args):
    from vesicle.impurities.linear_theory import stability_table

    return stability_table(
        b=args.b,
        a2=args.a2,
        lam=args.lam,
        d=args.d,
        c0=args.c0,
        p=args.p,
        a4=args.a4,
        l_max=args.l_max,
    )


def _impurity(args) -> dict:
    from vesicle.impurities import ImpurityParams, run_from_noise

    params = ImpurityParams(
        b=args.b, a2=args.a2, a4=args.a4, lam=args.lam, d=args.d, c0=args.c0, p=args.p
    )
    run = run_from_noise(
        params,
        n=args.n,
        t_end=args.t_end,
        seed=args.seed,
        l_noise=args.l_noise,
        amplitude=args.amplitude,
        n_frames=args.n_frames,
        rtol=args.rtol,
    )
    if args.out:
        from vesicle.model.datasets import write_netcdf

        write_netcdf(run.to_dataset(), args.out)
    return run.summary()


def _plot(args) -> str:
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


def _info(args) -> str:
    from vesicle import viewer

    return viewer.describe(viewer.open_result(args.file), name=str(args.file))


def _boundaries(args) -> dict:
    from vesicle.filaments.phase_boundaries import ring_boundaries, rod_boundaries

    kw = {"tol": args.tol, "max_wall": args.max_wall, "c0": args.c0}
    if args.family == "rod":
        return rod_boundaries(args.v, args.n, pressure=args.pressure, **kw)
    return ring_boundaries(
        args.v, args.n, ring_model=args.ring_model or "pinned", asymmetric=True, **kw
    )


def _branch(args) -> dict:
    from vesicle.filaments.phase_boundaries import branch_report, rod_branch_report

    init = args.init or _BRANCH_INITS[args.family][0]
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


def _curves(args) -> dict:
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


def _print_rows(rows) -> None:
    for row in rows:
        print("    " + ", ".join(f"{k} {_fmt(v)}" for k, v in row.items()))


def _fmt(v) -> str:
    return f"{v:.10g}" if isinstance(v, float) else str(v)


def _print_human(command: str, out) -> None:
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
    parser = build_parser()
    args = parser.parse_args(argv)
    handlers = {
        "relax": _relax,
        "limits": _limits,
        "stability": _stability,
        "impurity": _impurity,
        "plot": _plot,
        "info": _info,
        "boundaries": _boundaries,
        "branch": _branch,
        "curves": _curves,
    }
    try:
        _CHECKS.get(args.command, lambda _: None)(args)
        with limits():
            out = handlers[args.command](args)
    except ParameterError as exc:
        message = _message(args.command, args, exc)
        print(f"vesicle {args.command}: error: {message}", file=sys.stderr)
        return 2
    if isinstance(out, str):
        print(out)
    elif getattr(args, "json", False):
        print(json.dumps(jsonable(out)))
    else:
        _print_human(args.command, out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

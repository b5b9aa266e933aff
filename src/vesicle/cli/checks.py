"""The checks of the command line's flags, in one place: a bad value is one line naming
the flag and its valid range, and exit status 2.

* :func:`number` and :func:`integer`: the argparse types of the numeric flags (not a number,
  or not finite: argparse's one line and status 2);
* :func:`within` and :func:`int_within`: a value of a flag against its interval;
* ``check_<command>`` (:data:`CHECKS`): every flag of a subcommand checked before any
  computation.  Where the range depends on another flag the line gives it for that value:
  the ring radius at ``--v V`` must lie between r_min(V) and r_max(V), the radii of the
  two-spherical-caps limit (:func:`vesicle.model.limits.ring_limits`, Sec. 4), and a rod at
  ``--v 1`` must not be longer than 2, the pole distance of the unit sphere
  (:func:`vesicle.model.limits.rod_feasibility`);
* :data:`FLAGS` and :func:`error_line`: a :class:`~vesicle.errors.ParameterError` the
  library raises later is reported under the flag its parameter came from.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from vesicle.errors import ParameterError
from vesicle.pipeline.config import C0_MAX
from vesicle.pipeline.families import FAMILIES, FILAMENTS

__all__ = [
    "BRANCH_INITS",
    "CHECKS",
    "FLAGS",
    "check_continuation",
    "check_curves",
    "check_impurity",
    "check_limits",
    "check_plot",
    "check_relax",
    "check_stability",
    "check_sweeps",
    "error_line",
    "int_within",
    "integer",
    "number",
    "within",
]


def number(name):
    """The argparse type of a finite number given as ``name`` (a flag)."""

    def conv(text):
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {text!r}")
        return x

    return conv


def integer(name):
    """The argparse type of an integer given as ``name`` (a flag)."""

    def conv(text):
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None

    return conv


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


def within(flag, value, lo=None, hi=None, *, lo_open=False, hi_open=False, note="") -> None:
    """Refuse ``value`` of ``flag`` outside the interval; the message names both."""
    if value is None:
        return
    above = lo is None or value > lo or (not lo_open and value == lo)
    below = hi is None or value < hi or (not hi_open and value == hi)
    if not (above and below):
        raise ParameterError(
            flag, value, f"must lie in {_interval(lo, hi, lo_open, hi_open)}{note}"
        )


def int_within(flag, value, lo, hi=None, *, even=False, note="") -> None:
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
    within("--ring", args.ring, r_min, r_max, lo_open=r_min == 0.0, note=note)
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


def check_relax(args) -> None:
    if args.v is not None:
        within("--v", args.v, 0.0, 1.0, lo_open=True, note=" (reduced volume V/(4 pi R0^3/3))")
        if args.tension is not None:
            raise ParameterError("--tension", args.tension, "may only be given with --pressure")
    within("--c0", args.c0, -_C0_MAX, _C0_MAX)
    within("--init-v", args.init_v, 0.0, 1.0, lo_open=True, note=" (reduced volume of the start)")
    int_within("--n", args.n, *_N_RANGE, even=True, note=" (a node sits on the equator)")
    within("--tol", args.tol, 0.0, 1.0, lo_open=True)
    within("--max-wall", args.max_wall, 0.0, None, lo_open=True, note=" (seconds)")
    within("--rod", args.rod, 0.0, _ROD_MAX, lo_open=True, note=" (rod length ell, in R0)")
    if args.rod is not None and args.v is not None:
        _check_rod(args)
    _check_ring_model(args, "ring" if args.ring is not None else None)
    if args.ring is not None:
        _check_ring(args)


def check_limits(args) -> None:
    within("--v", args.v, 0.0, 1.0, lo_open=True, note=" (reduced volume V/(4 pi R0^3/3))")


def check_stability(args) -> None:
    within("--b", args.b, 0.0, None, lo_open=True)
    within("--d", args.d, 0.0, None, lo_open=True)
    int_within("--l-max", args.l_max, 1)


def check_impurity(args) -> None:
    within("--b", args.b, 0.0, None, lo_open=True)
    within("--a4", args.a4, 0.0, None)
    within("--d", args.d, 0.0, None, lo_open=True)
    within("--c0", args.c0, -_C0_MAX, _C0_MAX)
    int_within("--n", args.n, *_N_RANGE, even=True, note=" (a node sits on the equator)")
    within("--t-end", args.t_end, 0.0, None, lo_open=True)
    int_within("--seed", args.seed, 0)
    int_within("--l-noise", args.l_noise, 1, 400)
    within("--amplitude", args.amplitude, 0.0, 0.5)
    int_within("--n-frames", args.n_frames, 2, 100000)
    within("--rtol", args.rtol, 0.0, 1.0, lo_open=True, hi_open=True)


def check_plot(args) -> None:
    int_within("--dpi", args.dpi, 20, 1200)


def check_continuation(args) -> None:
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
    within("--v", args.v, 0.0, 1.0, lo_open=True, note=" (reduced volume V/(4 pi R0^3/3))")
    within("--c0", args.c0, -_C0_MAX, _C0_MAX)
    int_within("--n", args.n, *_N_RANGE, even=True, note=" (a node sits on the equator)")
    within("--tol", args.tol, 0.0, 1.0, lo_open=True)
    within("--max-wall", args.max_wall, 0.0, None, lo_open=True, note=" (seconds)")
    _check_ring_model(args, args.family)
    init = getattr(args, "init", None)
    if init is not None:
        inits = BRANCH_INITS[args.family]
        if init not in inits:
            raise ParameterError(
                "--init", init, f"must be {' or '.join(inits)} for the {args.family} branches"
            )


#: the branches ``vesicle branch FAMILY --init`` accepts (the first is the default)
BRANCH_INITS = {name: FAMILIES[name].default_inits for name in FILAMENTS}


def check_curves(args) -> None:
    int_within("--n", args.n, *_N_RANGE, even=True, note=" (a node sits on the equator)")
    within("--v-min", args.v_min, 0.0, 1.0, lo_open=True, note=" (reduced volume)")
    within("--v-max", args.v_max, 0.0, 1.0, lo_open=True, note=" (reduced volume)")
    if args.v_max <= args.v_min:
        raise ParameterError("--v-max", args.v_max, f"must exceed --v-min = {args.v_min:g}")
    within(
        "--v-start",
        args.v_start,
        args.v_min,
        args.v_max,
        note=" (the start volume lies in [--v-min, --v-max])",
    )
    within("--tol", args.tol, 0.0, 1.0, lo_open=True)
    within("--max-wall", args.max_wall, 0.0, None, lo_open=True, note=" (seconds)")
    for v in args.grid or ():
        within("--grid", v, 0.0, 1.0, lo_open=True, note=" (reduced volumes)")
    for path in args.branches or ():
        if not Path(path).is_file():
            raise ParameterError("--branches", path, "must be an existing branch file (netCDF)")


def _grid_values(text: str):
    """The --grid of ``vesicle sweep``: ``start:stop:step`` or a comma-separated list,
    checked as the sweep reads it (:func:`vesicle.pipeline.branch_jobs.grid_from_spec`)."""
    from vesicle.pipeline.branch_jobs import grid_from_spec

    try:
        if ":" in text:
            start, stop, step = (float(x) for x in text.split(":"))
            spec = {"start": start, "stop": stop, "step": step}
        else:
            spec = [float(x) for x in text.split(",")]
        grid_from_spec(spec)
    except ValueError as exc:
        raise ParameterError(
            "--grid",
            text,
            f"start:stop:step with step > 0 and stop >= start, or a list "
            f"a,b,c increasing strictly ({exc})",
        ) from None
    return spec


def _distinct(flag: str, values) -> None:
    if len(set(values)) < len(values):
        raise ParameterError(flag, list(values), "must not repeat a value")


def check_sweeps(args) -> None:
    """``sweep`` and ``located-boundaries``: every --v in (0, 1], N even, the tolerance, the
    budget, the ring model; ``sweep`` also its grid, inits, c0 and workers."""
    for v in args.v:
        within("--v", v, 0.0, 1.0, lo_open=True, note=" (reduced volume V/(4 pi R0^3/3))")
    _distinct("--v", args.v)
    int_within("--n", args.n, *_N_RANGE, even=True, note=" (a node sits on the equator)")
    within("--tol", args.tol, 0.0, 1.0, lo_open=True)
    within("--max-wall", args.max_wall, 0.0, None, lo_open=True, note=" (seconds)")
    _check_ring_model(args, args.family)
    if args.command != "sweep":
        return
    _grid_values(args.grid)
    for c0 in args.c0:
        within("--c0", c0, -_C0_MAX, _C0_MAX)
    _distinct("--c0", args.c0)
    int_within("--workers", args.workers, 1)
    inits = FAMILIES[args.family].inits
    for init in args.inits or ():
        if init not in inits:
            raise ParameterError(
                "--inits", init, f"must be among {', '.join(inits)} for the {args.family}"
            )


CHECKS = {
    "relax": check_relax,
    "limits": check_limits,
    "stability": check_stability,
    "impurity": check_impurity,
    "plot": check_plot,
    "boundaries": check_continuation,
    "branch": check_continuation,
    "curves": check_curves,
    "sweep": check_sweeps,
    "located-boundaries": check_sweeps,
}

#: the flags a library parameter name can come from, per subcommand (several: the one
#: whose value matches is taken)
FLAGS = {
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
#: the sweep commands' (the same names as their flags)
FLAGS["sweep"] = FLAGS["located-boundaries"] = {
    "v": ("--v",),
    "vs": ("--v",),
    "c0": ("--c0",),
    "N": ("--n",),
    "n": ("--n",),
    "tol": ("--tol",),
    "max_wall": ("--max-wall",),
    "ring_model": ("--ring-model",),
    "model": ("--ring-model",),
    "grid": ("--grid",),
    "inits": ("--inits",),
    "workers": ("--workers",),
}


def _as_flag(command: str, args, exc: ParameterError) -> ParameterError:
    """``exc`` renamed to the flag its parameter came from (unchanged if none)."""
    flags = FLAGS.get(command, {}).get(exc.name)
    if not flags:
        return exc
    flag = flags[0]
    for candidate in flags:
        given = getattr(args, candidate.lstrip("-").replace("-", "_"), None)
        if given is not None and given == exc.value:
            flag = candidate
            break
    return ParameterError(flag, exc.value, exc.valid)


def error_line(command: str, args, exc: ParameterError) -> str:
    """The line printed for ``exc``: the flag, the value given and the valid range."""
    exc = _as_flag(command, args, exc)
    if exc.value is None:  # a selection the file needs and the command line left out
        return f"{exc.name} must be given: {exc.valid}"
    return str(exc)

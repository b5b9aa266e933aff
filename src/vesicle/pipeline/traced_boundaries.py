r"""The phase boundaries of Figs. 2b and 3c as curves in v, by two-parameter continuation.

Each boundary is started from the special point of the family's branch file at a start
volume v₀ (:mod:`vesicle.filaments.rod.branches`, :mod:`vesicle.filaments.ring.branches`: every
branch of one
v continued once by the engine, its special points located on it; which stored state is
which boundary is read by :func:`vesicle.filaments.special_points.rod_points` and
:func:`vesicle.filaments.special_points.ring_points`, where each boundary is defined) and then
traced in v by :mod:`vesicle.numerics.two_parameter` on the filament systems of
:class:`vesicle.filaments.system.FilamentSystem` (the ring's ``_RingSystem``, the rod's
``_RodSystem``) with the reduced volume as the second parameter: the volume row
V/(v V_sphere) − 1 is the only one that depends on v, so ∂F/∂v = −V/(v² V_sphere) in that
row is exact (:meth:`~vesicle.filaments.system.FilamentSystem.volume_derivative`), and so is the
parameter derivative of the Jacobian (the volume row of J u, times −1/v).

What each boundary is, as a regular curve
    fold (``prolate_fold``, ``oblate_fold``)
        the mirror-symmetric Jacobian F_x singular: the minimally augmented system
        [F; g] with A = F_x (:class:`~vesicle.numerics.two_parameter.MinimallyAugmented`).
    symmetry-breaking branch point (``ell_branch_point``; ``ell_metastable_end`` where the
    branch point is supercritical)
        the mirror-antisymmetric block of the whole Jacobian singular at a symmetric state
        (a zero antisymmetric growth rate of −J y = μ B y: the block is singular exactly
        there): [F; g] with A = Q_e,antiᵀ J(Q_y x) Q_y,anti, g's gradient from the
        directional difference of J along the antisymmetric null vector (off the sector).
    zero of a force (``prolate_force_zero``, ``oblate_force_zero``, ``ell_free``)
        the filament's multiplier f = 0: a curve of free shapes with ρ_{N/2} = r (ring) or
        z_N − z_0 = ℓ (rod) (:class:`~vesicle.numerics.two_parameter.Conditioned`).
    energy crossing (``r_c``; ``ell_energy_crossing`` where the branch point is
    subcritical)
        two states at the same r (ℓ) with equal energies
        (:class:`~vesicle.numerics.two_parameter.Crossing`; the energy gradients by central
        differences of a batch of contours), started from the two states the branch file
        stores at the located crossing.  Where the branch point is supercritical the
        one-tube energy is below the symmetric one on the whole one-tube branch and the
        energies meet at the branch point
        (:func:`vesicle.filaments.special_points.rod_energy_crossing`),
        so ``ell_energy_crossing`` is the branch-point curve there.

What is not a regular special point, and how it is traced
    ``oblate_end``
        the oblate's first pass ends at its fold or where the poles touch, whichever comes
        first.  Below the v where the contact begins to cut the first pass the end is the
        curve of z_N = z_0 on the oblate (a condition), started from the last state of the
        oblate's lower side at :data:`V_CONTACT_START` and traced up to its fold in v,
        v_cut; above v_cut the end is the oblate's fold.  Two pieces (``piece`` says
        which), a jump in r at v_cut.
    ``ell_protrusion``
        the zero of min C2 over the nodes 3..(the widest parallel of the lobe)
        (:func:`vesicle.filaments.rod.protrusion_measure`): a minimum over nodes, smooth only while
        the same node holds it.  Traced per piece as the zero of C2 at that node, each
        piece ending where another node's C2 in the range turns negative (a test
        function); the next piece starts there with that node.  The curve has a kink at
        each switch.
    ``ell_metastable_end``
        a fold of the one-tube branch where the branch point is subcritical, a rising
        zero of the antisymmetric growth rate (a branch point of the symmetric branch)
        where it is supercritical.  Traced as the one the start's branch file says; where
        the criticality changes along the branch-point curve (the sign of its pitchfork
        coefficient) the tracing stops and the per-v points are the fallback
        (``fallback`` says where).
    Curves that end inside the range (a branch that stops existing, pole contact, a
    shape check failing) end there; the reason is in ``lower_end_reason`` and
    ``upper_end_reason``.  Where the end is a failure of the tracing rather than the
    boundary's own, the grid volumes past it are read per v from their branch files.

The same boundaries traced in the spontaneous curvature c0 at one v (:func:`traced_in_c0`:
the (c0, ℓ) and (c0, r) diagrams) are the same curves with c0 as the second parameter: c0
enters the residual only through the normal velocity's 2 c0 C1 C2 − ½ c0² H (Eq. 1's
variational derivative), a quadratic, so ∂F/∂c0 by a central difference is exact
(:meth:`~vesicle.filaments.system.FilamentSystem.c0_residual_derivative`), and so is the c0
derivative of the energy in a crossing; the branch files checked against are those of
each c0 at that v.  The ring's oblate end is then its fold (the pole-contact piece
belongs to the curves in v below v_cut).

The Dataset (:mod:`vesicle.pipeline.curves_dataset`, docs/pipeline.md lists its variables
with their units) has dims (boundary, point): the points of each curve, its method, start,
ends and their reasons, and its fallback.

This module holds the entry points (:func:`traced_boundaries` in v, :func:`traced_in_c0` in
c0, the Datasets of a tracing that produced nothing); the parts are modules of their own:
:mod:`vesicle.pipeline.second_parameter` (a filament system as a family in (λ, v) or
(λ, c0), the conditions of the boundaries), :mod:`vesicle.pipeline.curve_tracing` (one
curve traced both ways from a start), :mod:`vesicle.pipeline.curve_starts` (the branch
files), :mod:`vesicle.pipeline.ring_curves` and :mod:`vesicle.pipeline.rod_curves` (which
special point is traced as which curve), :mod:`vesicle.pipeline.curve_checks` (the check
against the per-v points and the fallback) and :mod:`vesicle.pipeline.curves_dataset`.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence

import xarray as xr

from vesicle.errors import ParameterError, check_choice, check_range
from vesicle.numerics.threads import limited
from vesicle.pipeline.config import C0_MAX
from vesicle.pipeline.curve_checks import AGREE_TOL as AGREE_TOL
from vesicle.pipeline.curve_checks import _cross_check, _fall_back
from vesicle.pipeline.curve_starts import (
    _BranchFiles,
    _key,
    branch_file_at,
    read_branch_files,
)
from vesicle.pipeline.curve_starts import _stored as _stored
from vesicle.pipeline.curve_starts import _x_of as _x_of
from vesicle.pipeline.curve_tracing import G_TOL as G_TOL
from vesicle.pipeline.curve_tracing import _Curve as _Curve
from vesicle.pipeline.curves_dataset import _as_c0_curves, _dataset, to_json
from vesicle.pipeline.families import FAMILIES as FAMILY_REGISTRY
from vesicle.pipeline.families import FILAMENTS
from vesicle.pipeline.ring_curves import V_CONTACT_START, _ring_curves
from vesicle.pipeline.ring_curves import _first_pass_state as _first_pass_state
from vesicle.pipeline.rod_curves import _criticality as _criticality
from vesicle.pipeline.rod_curves import _rod_curves
from vesicle.pipeline.second_parameter import _VolumeFamily as _VolumeFamily

__all__ = [
    "BOUNDARIES",
    "FAMILIES",
    "PAPER_GRID",
    "V_CONTACT_START",
    "V_START",
    "branch_file_at",
    "failed_c0_curves",
    "failed_curves",
    "read_branch_files",
    "to_json",
    "traced_boundaries",
    "traced_in_c0",
]

#: the two diagrams
FAMILIES = FILAMENTS

#: the v of config/paper.yaml's sweeps: 0.5, 0.525, ..., 0.95
PAPER_GRID = tuple(round(0.5 + 0.025 * k, 10) for k in range(19))

#: the boundaries of each diagram and what they are (the family registry)
BOUNDARIES = {name: FAMILY_REGISTRY[name].boundaries for name in FILAMENTS}

#: the reduced volume the curves are started from
V_START = 0.7


@limited
def traced_boundaries(
    family: str,
    v_range: tuple[float, float] = (0.5, 0.95),
    n: int = 120,
    tol: float = 1e-8,
    *,
    v_start: float = V_START,
    grid: Sequence[float] | None = None,
    max_wall: float = 1800.0,
    branches: Mapping[float, xr.Dataset] | None = None,
    c0: float | None = None,
) -> xr.Dataset:
    """The boundary curves of the ``family`` diagram (``rod``: Fig. 2b in (v, ℓ);
    ``ring``: Fig. 3c in (v, r)) over ``v_range`` at N = ``n`` intervals (module
    docstring), each started at ``v_start`` (moved into the range if outside it) from its
    special point in the family's branch file there and traced in v, every ``grid``
    volume in the range solved exactly (default :data:`PAPER_GRID`).

    ``branches``: branch files by v (of :mod:`vesicle.filaments.rod.branches` or
    :mod:`vesicle.filaments.ring.branches` at this N and ``tol``): the start's, the ring's contact
    start's (:data:`V_CONTACT_START`) and those of the grid volumes where a curve falls
    back on per-v location; a v not given is computed here (:func:`branch_file_at`).
    ``max_wall``: wall-time budget of each curve's systems, seconds.  ``c0``: the
    spontaneous curvature of every branch file and curve (None: that of the given branch
    files, which must share one; 0 if none is given).
    """
    family = check_choice("family", family, FAMILIES)
    v_min, v_max = (float(a) for a in v_range)
    check_range("v_min", v_min, 0.0, 1.0, lo_open=True)
    check_range("v_max", v_max, 0.0, 1.0, lo_open=True)
    if not v_min < v_max:
        raise ParameterError("v_max", v_max, f"must exceed v_min = {v_min:g}")
    check_range("max_wall", max_wall, 0.0, None, lo_open=True)
    v0 = _key(min(max(float(v_start), v_min), v_max))
    grid = PAPER_GRID if grid is None else tuple(_key(g) for g in grid)
    t0 = time.perf_counter()
    if c0 is not None:
        c0 = check_range("c0", c0, -C0_MAX, C0_MAX)
    files = _BranchFiles(family, n, tol, float(max_wall), branches, c0=c0)
    fn = _rod_curves if family == "rod" else _ring_curves
    pieces, info = fn(v0, v_min, v_max, grid, files, float(max_wall))
    info["c0"] = float(files.get(v0).attrs.get("c0", 0.0))
    _cross_check(family, pieces, info, grid, files)
    _fall_back(family, pieces, info, grid, (v_min, v_max), files)
    wall = time.perf_counter() - t0
    return _dataset(family, pieces, info, grid, n, tol, (v_min, v_max), wall, files)


@limited
def traced_in_c0(
    family: str,
    v: float = V_START,
    c0_range: tuple[float, float] = (-1.0, 2.0),
    n: int = 120,
    tol: float = 1e-8,
    *,
    c0_start: float = 0.0,
    grid: Sequence[float] | None = None,
    max_wall: float = 1800.0,
    branches: Mapping[float, xr.Dataset] | None = None,
) -> xr.Dataset:
    """The boundaries of the ``family`` diagram at one reduced volume ``v`` as curves in
    the spontaneous curvature c0 (Eq. 1) over ``c0_range``: the (c0, ℓ) diagram of the rod,
    the (c0, r) one of the ring.  The same tracing as :func:`traced_boundaries` with c0 as
    the second parameter (:class:`_VolumeFamily` ``second="c0"``): each boundary started
    from its special point in the branch file at ``c0_start`` (moved into the range) and
    every ``grid`` c0 in the range (default: the ends) solved exactly and checked against
    its branch file where it is at hand.  The ring's oblate end is traced as the end the
    start has (its fold; the pole-contact piece of the curves in v is not started).

    ``branches``: branch files at ``v`` by c0 (:func:`read_branch_files` with
    ``by="c0"``); a c0 not given is computed here.  The Dataset is that of
    :func:`traced_boundaries` with the variables named after v named after c0 (``c0``,
    ``start_c0``, ``lower_end_c0``, ``upper_end_c0``, ``per_c0_location``) and the
    attributes ``parameter`` = ``c0``, ``v``, ``c0_min``, ``c0_max``, ``c0_start``.
    """
    family = check_choice("family", family, FAMILIES)
    v = check_range("v", v, 0.0, 1.0, lo_open=True)
    lo, hi = (check_range(k, x, -C0_MAX, C0_MAX) for k, x in zip(("c0_min", "c0_max"), c0_range))
    if not lo < hi:
        raise ParameterError("c0_max", hi, f"must exceed c0_min = {lo:g}")
    check_range("max_wall", max_wall, 0.0, None, lo_open=True)
    mu0 = _key(min(max(float(c0_start), lo), hi))
    grid = (lo, hi) if grid is None else tuple(_key(g) for g in grid)
    t0 = time.perf_counter()
    files = _BranchFiles(family, n, tol, float(max_wall), branches, second="c0", v=v)
    fn = _rod_curves if family == "rod" else _ring_curves
    pieces, info = fn(mu0, lo, hi, grid, files, float(max_wall))
    _cross_check(family, pieces, info, grid, files)
    _fall_back(family, pieces, info, grid, (lo, hi), files)
    wall = time.perf_counter() - t0
    ds = _dataset(family, pieces, info, grid, n, tol, (lo, hi), wall, files)
    return _as_c0_curves(ds, v, (lo, hi), mu0)


def failed_curves(
    family: str,
    v_range: tuple[float, float],
    n: int,
    tol: float,
    message: str,
    *,
    v_start: float = V_START,
    grid: Sequence[float] = (),
) -> xr.Dataset:
    """The Dataset of a tracing that produced nothing: every boundary without points, its
    end reasons and the ``message`` attribute saying why (``failed`` = 1)."""
    family = check_choice("family", family, FAMILIES)
    info = {"start": {"v": float(v_start), "wall_time": 0.0}}
    info.update({name: {"note": message} for name, _ in BOUNDARIES[family]})
    files = _BranchFiles(family, n, tol, 1.0, None)
    ds = _dataset(family, {}, info, tuple(grid), n, tol, v_range, 0.0, files)
    ds.attrs.update(failed=1, message=str(message))
    return ds


def failed_c0_curves(
    family: str,
    v: float,
    c0_range: tuple[float, float],
    n: int,
    tol: float,
    message: str,
    *,
    c0_start: float = 0.0,
    grid: Sequence[float] = (),
) -> xr.Dataset:
    """The Dataset of a tracing in c0 (:func:`traced_in_c0`) that produced nothing, as
    :func:`failed_curves`."""
    ds = failed_curves(family, (V_START, V_START), n, tol, message, v_start=c0_start, grid=grid)
    return _as_c0_curves(ds, v, c0_range, c0_start)

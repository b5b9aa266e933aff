r"""The rod's boundary curves (Fig. 2b in (v, ℓ)): which special point is traced as which curve.

Each boundary of the rod (:data:`vesicle.pipeline.families.FAMILIES`) is started from the
state the start's branch file stores for it (:mod:`vesicle.pipeline.curve_starts`) and traced
(:mod:`vesicle.pipeline.curve_tracing`) as the zero of one condition on the rod system
(:mod:`vesicle.pipeline.second_parameter`):

* ``ell_free``: the rod force f of Eq. 15 zero, a curve of free shapes with z_N − z_0 = ℓ;
* ``ell_branch_point`` (and ``ell_metastable_end`` where the branch point is
  supercritical): the mirror-antisymmetric block of the whole Jacobian singular at a
  symmetric state (a zero antisymmetric growth rate), a minimally augmented system; its
  type along the curve is the sign of the pitchfork coefficient (:func:`_criticality`);
* ``ell_energy_crossing``: where the branch point is subcritical, a symmetric and a
  one-tube state at the same ℓ with equal energies of Eq. 1; where it is supercritical the
  energies meet at the branch point
  (:func:`vesicle.filaments.special_points.rod_energy_crossing`), so the curve is the
  branch point's;
* ``ell_metastable_end``: a fold of the one-tube branch where the branch point is
  subcritical, a rising zero of the antisymmetric growth rate where it is supercritical;
  where the type changes along the branch-point curve the tracing stops there;
* ``ell_protrusion``: the zero of min C2 (Eq. 8) over the nodes 3..(the widest parallel of
  the lobe) (:func:`vesicle.filaments.rod.protrusion_measure`), smooth only while one node
  holds the minimum: traced per piece as the zero of C2 at that node, a new piece where
  another node's C2 turns negative (:func:`_protrusion`; a kink at each switch).
"""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.sparse as sp

from vesicle.filaments import special_points
from vesicle.model.geometry import Geometry
from vesicle.numerics.continuation import CALLBACK_ERRORS, factorised
from vesicle.numerics.two_parameter import (
    Conditioned,
    Crossing,
    MinimallyAugmented,
    pitchfork_coefficient,
)
from vesicle.pipeline.curve_starts import _BranchFiles, _stored, _usable, _x_of
from vesicle.pipeline.curve_tracing import (
    ENERGY_TOL,
    G_TOL,
    _Curve,
    _drop_first,
    _Piece,
)
from vesicle.pipeline.families import FAMILIES
from vesicle.pipeline.second_parameter import CURVATURE_TOL, _VolumeFamily

__all__ = ["MAX_PIECES", "SWITCH_TOL"]


def _lobe_min_node(geo: Geometry, exclude: int | None = None) -> tuple[int, float]:
    """The node 3..i (i the widest parallel of the lobe at pole 0) of the smallest C2, and
    that C2 (:func:`vesicle.filaments.rod.protrusion_measure` on one side; ``exclude`` left out)."""
    rho, c2 = geo.rho, geo.c2
    half = len(rho) // 2
    drop = np.flatnonzero(np.diff(rho[: half + 1]) < 0.0)
    i_max = int(drop[0]) if drop.size else half
    nodes = [j for j in range(3, i_max + 1) if j != exclude]
    if not nodes:
        return -1, math.inf
    j = min(nodes, key=lambda k: c2[k])
    return int(j), float(c2[j])


#: the switches between the protrusion curve's pieces are located to this in v (a grid
#: volume within it of a switch would be solved on the other piece: a kink, no error)
SWITCH_TOL = 1e-8

#: pieces of the protrusion curve per direction, at most (at N = 120 the node of the
#: smallest C2 moves by one node every 0.02-0.05 in v)
MAX_PIECES = 80


def _protrusion(fam_factory, x0, ell0, v0, v_min, v_max, grid) -> tuple[list[_Piece], dict]:
    """The zero of the protrusion measure traced per piece of one node (module
    docstring): each direction from the start, a new piece where another node's C2 turns
    negative."""
    t0 = time.perf_counter()
    runs = {}
    nodes_used = []
    for direction in (-1, 1):
        fam = fam_factory()
        node, _ = _lobe_min_node(fam.geometry(x0))
        z, v = np.append(x0, ell0), v0
        out = []
        for _ in range(MAX_PIECES):
            ext = Conditioned(fam.family, fam.curvature_condition(node))

            # the node the last piece ended on has C2 = 0 to the switch's tolerance at the
            # start of this one: the test is shifted by twice its size there (and by ten
            # times C2's tolerance), so that it does not stop the piece at once
            at_start = _lobe_min_node(fam.geometry(z[:-1]), exclude=node)[1]
            shift = 10 * CURVATURE_TOL + 2 * max(0.0, -at_start)

            def others(p, fam=fam, node=node, shift=shift):
                return _lobe_min_node(fam.geometry(p.x[:-1]), exclude=node)[1] + shift

            curve = _Curve(ext, [fam], [x0.size])
            b = curve.run(
                z,
                v,
                v_min,
                v_max,
                grid,
                direction,
                tests={"others": others},
                stop_at=("others",),
                locate_tol=SWITCH_TOL,
            )
            if b.lam.size == 0:
                break
            out.append((curve, b, node))
            nodes_used.append(node)
            stop = b.special[-1] if b.special else None
            if b.status != "stopped" or stop.kind == "fold":
                break
            z, v = stop.x, float(stop.lam)
            node = _lobe_min_node(fam.geometry(z[:-1]), exclude=node)[0]
        runs[direction] = out
    pieces = []
    for curve, b, node in runs[-1][::-1]:
        pieces.append(curve.piece(b, None, f"C2 = 0 at node {node}"))
    for k, (curve, b, node) in enumerate(runs[1]):
        first = k == 0 and pieces
        p = curve.piece(None, b, f"C2 = 0 at node {node}")
        if first:  # the start is already the last point of the lower side
            p = _drop_first(p)
        pieces.append(p)
    if pieces:
        pieces[0].meta["wall_time"] = time.perf_counter() - t0
    return pieces, {"nodes": sorted(set(nodes_used))}


def _criticality(fam: _VolumeFamily, ext: MinimallyAugmented, piece: _Piece) -> np.ndarray:
    """c of ℓ − ℓ_bp = c a² (:func:`vesicle.numerics.two_parameter.pitchfork_coefficient`, a the
    amplitude along the antisymmetric null vector scaled to a largest entry 1) at the
    grid points of the branch-point curve (NaN elsewhere): c > 0 supercritical (the
    one-tube branch toward longer rods), c < 0 subcritical; and its error, from the
    same differences with twice the step."""
    fs = fam.fs
    out = np.full(piece.v.size, np.nan)
    err = np.full(piece.v.size, np.nan)
    for k, (st, v, ell, grid) in enumerate(
        zip(piece.states, piece.v, piece.location, piece.on_grid)
    ):
        if not grid:
            continue
        x = st[0][1]
        try:
            _, w, psi = ext.test(x, ell, v)
            phi = np.asarray(fs.qy_anti @ w).ravel()
            scale = float(np.max(np.abs(phi)))
            phi = phi / scale
            left = np.asarray(fs.qe_anti @ psi).ravel()
            f_x, f_lam, _ = fam.jacobian(x, ell, v)
            lu = factorised(sp.csc_matrix(f_x))
            y_lam = fs.lift(-lu.solve(np.asarray(f_lam)))
            y = fs.lift(x)

            def whole(yy):
                return fs.sysm.residual(yy, yy, 0.0)[0]

            def solve_sym(r, lu=lu):
                return fs.lift(lu.solve(np.asarray(fs.qe_t @ r).ravel()))

            c1 = pitchfork_coefficient(whole, y, phi, left, y_lam, solve_sym, step=1e-3)
            c2 = pitchfork_coefficient(whole, y, phi, left, y_lam, solve_sym, step=2e-3)
            out[k] = c1
            err[k] = abs(c2 - c1) / 3.0 + 1e-12 * abs(c1)  # the h² term of the differences
        except CALLBACK_ERRORS:
            continue
    return out, err


def _same_type(bp: _Piece, kind: str, info: dict, name: str) -> _Piece:
    """The branch-point curve as the boundary ``name`` where the branch point has the
    type it has at the start (the sign of the pitchfork coefficient there): cut at the
    first grid volume on each side where the sign differs (past it the tracing stops and
    the per-v location takes over)."""
    c = bp.meta.get("pitchfork", np.full(bp.v.size, np.nan))
    err = bp.meta.get("pitchfork_error", np.zeros(bp.v.size))
    want = 1.0 if kind == "supercritical" else -1.0
    # the other type only where c has the other sign by more than three times its error
    # and by more than 1e-3 of its largest size on the curve (below that the pitchfork is
    # degenerate to within what the per-v functions resolve: at N = 120 c falls from 3.1
    # at v = 0.7 to -4e-4 at v = 0.95, where vesicle.filaments.phase_boundaries finds the one-tube
    # branch
    # supercritical at its amplitude 0.02; reported in pitchfork_coefficient, not cut)
    size = float(np.nanmax(np.abs(c))) if np.any(np.isfinite(c)) else 0.0
    bad = np.flatnonzero(np.isfinite(c) & (want * c < -np.maximum(3.0 * err, 1e-3 * size)))
    if not bad.size:
        return bp
    i0 = int(np.argmin(np.abs(bp.v - float(info["start"]["v"]))))
    lo = max([i for i in bad if i < i0], default=-1) + 1
    hi = min([i for i in bad if i > i0], default=bp.v.size)
    cut = _Piece(
        v=bp.v[lo:hi],
        location=bp.location[lo:hi],
        states=bp.states[lo:hi],
        on_grid=bp.on_grid[lo:hi],
        lower_end=bp.lower_end
        if lo == 0
        else f"the branch point changes type near "
        f"v={bp.v[lo - 1]:.6g} (pitchfork coefficient {c[lo - 1]:.3g})",
        upper_end=bp.upper_end
        if hi == bp.v.size
        else f"the branch point changes type near "
        f"v={bp.v[hi]:.6g} (pitchfork coefficient {c[hi]:.3g})",
        label=bp.label,
        meta=dict(bp.meta),
    )
    info.setdefault(name, {})["type_change"] = "yes"
    return cut


def _within_type(piece: _Piece, bp: _Piece, kind: str, info: dict, name: str) -> _Piece:
    """``piece`` kept over the v range where the branch point has its start type."""
    cut = _same_type(bp, kind, info, name)
    if cut is bp:
        return piece
    lo, hi = float(cut.v.min()), float(cut.v.max())
    keep = (piece.v >= lo) & (piece.v <= hi)
    out = _Piece(
        v=piece.v[keep],
        location=piece.location[keep],
        states=[st for st, k in zip(piece.states, keep) if k],
        on_grid=piece.on_grid[keep],
        lower_end=cut.lower_end,
        upper_end=cut.upper_end,
        label=piece.label,
        meta=dict(piece.meta),
    )
    return out


def _fold_of(sector, central=False):
    """The minimally augmented system of the ``sector`` block singular, for a family."""
    # an antisymmetric block is crossed transversally by the symmetric branch (F_x
    # regular): its tolerance is a bound on the error in ℓ; a fold's a distance
    scale = "branch" if sector == "antisymmetric" else "gradient"
    return lambda fam: MinimallyAugmented(
        fam.family, fam.block(sector, central), g_tol=G_TOL, scale=scale
    )


def _supercritical_ends(traced, ds0, start, pieces, info, bp, kind) -> None:
    """Where the branch point is supercritical at the start: the energy crossing is the
    branch-point curve ``bp`` (while it keeps its type), the metastable end the rising zero
    of a growth rate, ``traced`` and kept where the branch point keeps its type."""
    if bp is not None:
        pieces["ell_energy_crossing"] = [_same_type(bp, kind, info, "ell_energy_crossing")]
        info["ell_energy_crossing"] = {
            "method": "branch point (supercritical at the start: the energies meet "
            "there; " + str(start["energy_crossing_method"]) + ")",
            "start_location": start["ell_energy_crossing"],
        }
    names = ("growth_antisymmetric", "growth_symmetric")
    i = _stored(ds0, "symmetric", "zero", start["ell_metastable_end"], names)
    if i is not None:
        name = str(ds0["name"].values[i])
        sector = "antisymmetric" if name == "growth_antisymmetric" else "symmetric"
        end_piece = traced(
            "ell_metastable_end",
            i,
            _fold_of(sector),
            f"rising zero of the {sector} growth rate (supercritical at the start): "
            f"minimally augmented {sector} block",
        )
        if bp is not None:
            pieces["ell_metastable_end"] = [
                _within_type(end_piece, bp, kind, info, "ell_metastable_end")
            ]


def _subcritical_ends(traced, family, ds0, start, pieces, info, v0, v_range, grid) -> None:
    """Where the branch point is subcritical at the start: the metastable end is the
    fold of the one-tube branch, the energy crossing that of the symmetric and one-tube
    states (from the two states the branch file stores there)."""
    v_min, v_max = v_range
    i = _stored(ds0, "one_tube", "fold", start["ell_metastable_end"])
    if i is not None:
        traced(
            "ell_metastable_end",
            i,
            _fold_of("symmetric"),
            "fold of the one-tube branch (subcritical at the start): minimally "
            "augmented F_x of the whole space",
            sector="full",
        )
    ell = start["ell_energy_crossing"]
    ia = _stored(ds0, "symmetric", "crossing", ell)
    ib = _stored(ds0, "one_tube", "crossing", ell)
    if ia is not None and ib is not None:
        fa, fb = family(), family("full")
        xa, xb = _x_of(fa.fs, ds0, ia), _x_of(fb.fs, ds0, ib)
        ext = Crossing(
            fa.family,
            fb.family,
            fa.energy_scalar(),
            fb.energy_scalar(),
            xa.size,
            tol=ENERGY_TOL,
        )
        curve = _Curve(ext, [fa, fb], [xa.size, xb.size])
        piece, _, _ = curve.both(
            np.concatenate((xa, xb, [ell])), v0, v_min, v_max, grid, "energy crossing"
        )
        pieces["ell_energy_crossing"] = [piece]
        info["ell_energy_crossing"] = {
            "method": "energy crossing of the symmetric and one-tube states",
            "start_location": ell,
        }


def _rod_curves(v0, v_min, v_max, grid, files: _BranchFiles, max_wall) -> tuple[dict, dict]:
    """The rod's boundary curves (module docstring) over [v_min, v_max] of the second
    parameter, each started at v0 from the branch file there (``files``) and solved at
    every ``grid`` value: (pieces by boundary, what is known of each: method, start,
    notes)."""
    from vesicle.filaments.rod import continuation as rod
    from vesicle.model.gauge import POINT_LOAD

    n, tol = files.n, files.tol
    t0 = time.perf_counter()
    ds0 = _usable(files.get(v0), v0, "rod")
    start = special_points.rod_points(ds0)
    at_v, c0 = files.at(v0)
    t_start = time.perf_counter() - t0
    problem = rod.rod_problem(at_v, None, c0=c0, gauge=POINT_LOAD)

    def family(sector: str = "symmetric") -> _VolumeFamily:
        fs = rod._RodSystem(problem, n, tol, POINT_LOAD, sector)
        fs.deadline = time.perf_counter() + max_wall
        return _VolumeFamily(fs, files.second)

    pieces: dict[str, list[_Piece]] = {}
    info: dict[str, dict] = {"start": {"v": v0, "wall_time": t_start, "per_v": start}}
    kind = start["branch_point_type"]

    def traced(name, i, ext_for, method, sector="symmetric"):
        fam = family(sector)
        ext = ext_for(fam)
        x0 = _x_of(fam.fs, ds0, i)
        ell0 = float(ds0["ell"].values[i])
        curve = _Curve(ext, [fam], [x0.size])
        piece, _, _ = curve.both(np.append(x0, ell0), v0, v_min, v_max, grid, name)
        pieces[name] = [piece]
        info[name] = {"method": method, "start_location": ell0}
        piece.meta["system"] = (fam, ext)
        return piece

    i = _stored(ds0, "symmetric", "zero", start["ell_free"], ("force",))
    if i is not None:
        traced(
            "ell_free",
            i,
            lambda fam: Conditioned(fam.family, fam.force_condition()),
            "zero of the rod force (free shapes, f = 0)",
        )
    i = _stored(ds0, "symmetric", "zero", start["ell_branch_point"], ("growth_antisymmetric",))
    bp = None
    if i is not None:
        bp = traced(
            "ell_branch_point",
            i,
            _fold_of("antisymmetric"),
            "branch point: minimally augmented antisymmetric block of the Jacobian",
        )
    i = _stored(ds0, "symmetric", "zero", start["ell_protrusion"], ("protrusion",))
    if i is not None:
        fam = family()
        x0 = _x_of(fam.fs, ds0, i)
        ell0 = float(ds0["ell"].values[i])
        ps, meta = _protrusion(family, x0, ell0, v0, v_min, v_max, grid)
        pieces["ell_protrusion"] = ps
        info["ell_protrusion"] = {
            "method": "zero of C2 at the node of the smallest C2 of the lobe, per piece "
            "(a new piece where another node's C2 turns negative)",
            "start_location": ell0,
            **meta,
        }
    if bp is not None:
        fam, ext = bp.meta["system"]
        t1 = time.perf_counter()
        bp.meta["pitchfork"], bp.meta["pitchfork_error"] = _criticality(fam, ext, bp)
        bp.meta["wall_time"] += time.perf_counter() - t1
    if kind == "supercritical":
        _supercritical_ends(traced, ds0, start, pieces, info, bp, kind)
    elif kind == "subcritical":
        _subcritical_ends(traced, family, ds0, start, pieces, info, v0, (v_min, v_max), grid)
    for name, _ in FAMILIES["rod"].boundaries:
        info.setdefault(name, {"method": "", "note": f"not found at the start v={v0:g}"})
    info["branch_point_type_at_start"] = kind
    return pieces, info

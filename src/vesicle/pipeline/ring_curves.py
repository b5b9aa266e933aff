r"""The ring's boundary curves (Fig. 3c in (v, r)): which special point is traced as which curve.

Each boundary of the ring (:data:`vesicle.pipeline.families.FAMILIES`) is started from the
state the start's branch file stores for it (:mod:`vesicle.pipeline.curve_starts`) and traced
(:mod:`vesicle.pipeline.curve_tracing`) as the zero of one condition on the ring system
(:mod:`vesicle.pipeline.second_parameter`):

* the folds ``prolate_fold``, ``oblate_fold``: F_x of the symmetric sector singular (a
  minimally augmented system);
* the force zeros ``prolate_force_zero``, ``oblate_force_zero``: the ring force f of
  Eq. (ring2) zero, a curve of free shapes with ρ_{N/2} = r;
* the energy crossing ``r_c``: a prolate and an oblate state at the same r with equal
  energies of Eq. 1, started from the two states the branch file stores there;
* the oblate's end ``oblate_end``: the oblate's first pass ends at its fold or where the
  poles touch, whichever comes first.  Below the v where the contact begins to cut the
  first pass (v_cut) the end is the curve of z_N = z_0 on the oblate, started from the last
  state of the oblate's lower side at :data:`V_CONTACT_START` and traced up to its fold in
  v; above v_cut the end is the oblate's fold: two pieces, a jump in r at v_cut.  Traced in
  c0 at one v, the oblate's end is the one the start has.
"""

from __future__ import annotations

import time

import numpy as np
import xarray as xr

from vesicle.filaments import branch_file, special_points
from vesicle.numerics.two_parameter import Conditioned, Crossing, MinimallyAugmented
from vesicle.pipeline.curve_starts import _BranchFiles, _stored, _usable, _x_of
from vesicle.pipeline.curve_tracing import ENERGY_TOL, G_TOL, _Curve, _Piece
from vesicle.pipeline.second_parameter import _VolumeFamily

__all__ = ["V_CONTACT_START"]

#: the reduced volume the oblate's pole-contact end is started from (below the v where
#: the first pass of the oblate begins to be cut by pole contact: v_cut = 0.66454 at
#: N = 120, in (0.65, 0.7) at N = 32)
V_CONTACT_START = 0.6


def _first_pass_state(ds: xr.Dataset, source: str, kind: str, value, names=()) -> int | None:
    """The stored special point of the first pass (segment 0) at exactly ``value``."""
    i = _stored(ds, source, kind, value, names)
    if i is not None and int(ds["segment"].values[i]) != 0:
        return None
    return i


def _lower_end_state(ds: xr.Dataset, source: str) -> int:
    """The last stored step of the lower side of a ring branch."""
    steps = branch_file.select(ds, source, ("free", "step", "bound"))
    return int(steps[np.argmin(ds["arclength"].values[steps])])


def _contact_end(family, files: _BranchFiles, v0, v_min, v_max, grid, info) -> tuple:
    """The oblate's pole-contact end (module docstring) and v_cut, the v of its fold in v
    (None, None where the oblate at :data:`V_CONTACT_START` does not end by pole contact,
    or the curves are traced in c0).

    Started below the v where the contact begins to cut the first pass, traced up to its
    fold in v (there the pole distance along the branch touches zero: above it the first
    pass reaches the oblate's fold); in v only: traced in c0 at one v, the oblate's end is
    the one the start's v has."""
    v_cut, contact = None, None
    vc = V_CONTACT_START
    if files.second == "v" and vc < v0:  # (below v_min too: v_cut may lie inside the range)
        t1 = time.perf_counter()
        ds_c = _usable(files.oblate(vc), vc, "ring")
        at = special_points.ring_points(ds_c)
        info["start_contact"] = {"v": vc, "wall_time": time.perf_counter() - t1}
        if at["oblate_fold"] is None and str(at["oblate_end_reason"]).startswith("pole contact"):
            fam = family()
            i_c = _lower_end_state(ds_c, "oblate")
            x_c = _x_of(fam.fs, ds_c, i_c)
            r_end = float(ds_c["r"].values[i_c])
            ext = Conditioned(fam.family, fam.contact_condition())
            curve = _Curve(ext, [fam], [x_c.size], contact=True)
            curve.v_range, curve.grid = (v_min, v_max), tuple(grid)  # the points kept
            z_c = np.append(x_c, r_end)
            t2 = time.perf_counter()
            lo_c = min(v_min, vc)
            at_ends = (v_min, *grid)  # v_min a target also when the start lies below it
            lower = curve.run(z_c, vc, lo_c, v_max, at_ends, -1) if vc > v_min else None
            upper = curve.run(z_c, vc, lo_c, v_max, at_ends, 1, stop_at=("fold",))
            if upper.lam.size and (lower is None or lower.lam.size):
                contact = curve.piece(lower, upper, "pole contact")
                contact.meta["wall_time"] = time.perf_counter() - t2
                if upper.status == "stopped":
                    v_cut = float(upper.lam[-1])
                    contact.upper_end = (
                        f"fold in v at v={v_cut:.10g}: above it the poles of the oblate's "
                        "first pass do not touch (the end is its fold)"
                    )
                info["oblate_end"] = {"contact_start_location": float(at["oblate_end"])}
    return contact, v_cut


def _folds_and_force_zeros(family, record, ds0, start, info, v0, lows, v_max, grid, cut_note):
    """The folds (minimally augmented on F_x of the symmetric sector) and the force zeros
    (curves of free shapes) of both ring branches, each ``record``-ed; ``lows``: the lower
    end of the range of the prolate's and of the oblate's curves."""
    v_min, low_oblate = lows
    # folds: minimally augmented on F_x of the symmetric sector
    for name, source, lo in (
        ("prolate_fold", "prolate", v_min),
        ("oblate_fold", "oblate", low_oblate),
    ):
        r0 = start[name]
        i = _first_pass_state(ds0, source, "fold", r0)
        if i is None:
            info[name] = {"method": "fold", "note": f"no {name} at the start v={v0:g}"}
            continue
        fam = family()
        ext = MinimallyAugmented(fam.family, fam.block("symmetric"), g_tol=G_TOL)
        x0 = _x_of(fam.fs, ds0, i)
        curve = _Curve(ext, [fam], [x0.size])
        piece, _, _ = curve.both(np.append(x0, r0), v0, lo, v_max, grid, "fold")
        extra = cut_note if name == "oblate_fold" else {}
        record(name, piece, "fold: minimally augmented F_x (symmetric sector)", r0, **extra)
    # force zeros: curves of free shapes
    for name, source, lo in (
        ("prolate_force_zero", "prolate", v_min),
        ("oblate_force_zero", "oblate", low_oblate),
    ):
        r0 = start[name]
        i = _first_pass_state(ds0, source, "zero", r0, ("force",))
        if i is None:
            info[name] = {"method": "force zero", "note": f"no {name} at the start v={v0:g}"}
            continue
        fam = family()
        ext = Conditioned(fam.family, fam.force_condition())
        x0 = _x_of(fam.fs, ds0, i)
        piece, _, _ = _Curve(ext, [fam], [x0.size]).both(
            np.append(x0, r0), v0, lo, v_max, grid, "force zero"
        )
        extra = cut_note if name == "oblate_force_zero" else {}
        record(name, piece, "zero of the ring force (free shapes, f = 0)", r0, **extra)


def _ring_curves(v0, v_min, v_max, grid, files: _BranchFiles, max_wall) -> tuple[dict, dict]:
    """The ring's boundary curves (module docstring) over [v_min, v_max] of the second
    parameter, each started at v0 from the branch file there (``files``) and solved at
    every ``grid`` value: (pieces by boundary, what is known of each: method, start,
    notes)."""
    from vesicle.filaments import ring

    n, tol = files.n, files.tol
    t0 = time.perf_counter()
    ds0 = _usable(files.get(v0), v0, "ring")
    start = special_points.ring_points(ds0)
    at_v, c0 = files.at(v0)
    t_start = time.perf_counter() - t0

    def family():
        fs = ring._RingSystem(at_v, n, tol, ring.RING_GAUGE, c0)
        fs.deadline = time.perf_counter() + max_wall
        return _VolumeFamily(fs, files.second)

    pieces: dict[str, list[_Piece]] = {}
    info: dict[str, dict] = {"start": {"v": v0, "wall_time": t_start, "per_v": start}}

    def record(name, piece, method, started_from, **extra):
        if "lower_cut" in extra:
            piece.lower_end = extra["lower_cut"]
        pieces.setdefault(name, []).append(piece)
        info.setdefault(name, {}).update(method=method, start_location=started_from, **extra)

    contact, v_cut = _contact_end(family, files, v0, v_min, v_max, grid, info)
    if v_cut is not None and v_cut <= v_min:
        contact = None  # the contact cuts the first pass only below the range
    low_oblate = v_min if v_cut is None else max(v_min, v_cut)
    cut_note = (
        {}
        if v_cut is None
        else {
            "lower_cut": f"below v={v_cut:.10g} the oblate's first pass ends by pole "
            "contact before this boundary (per-v: none)"
        }
    )

    _folds_and_force_zeros(
        family, record, ds0, start, info, v0, (v_min, low_oblate), v_max, grid, cut_note
    )
    # the energy crossing, from the two states the branch file stores there
    r0 = start["r_c"]
    ia = _stored(ds0, "prolate", "crossing", r0)
    ib = _stored(ds0, "oblate", "crossing", r0)
    if ia is not None and ib is not None:
        fa, fb = family(), family()
        xa, xb = _x_of(fa.fs, ds0, ia), _x_of(fb.fs, ds0, ib)
        ext = Crossing(
            fa.family, fb.family, fa.energy_scalar(), fb.energy_scalar(), xa.size, tol=ENERGY_TOL
        )
        curve = _Curve(ext, [fa, fb], [xa.size, xb.size])
        piece, _, _ = curve.both(np.concatenate((xa, xb, [r0])), v0, low_oblate, v_max, grid, "r_c")
        record(
            "r_c",
            piece,
            "energy crossing: prolate and oblate states, equal energies",
            r0,
            **cut_note,
        )
    else:
        info["r_c"] = {"method": "energy crossing", "note": start.get("r_c_note", "")}
    # the oblate's end: pole contact below v_cut, its fold above
    ends = [p for p in (contact, *pieces.get("oblate_fold", [])) if p is not None]
    if ends:
        pieces["oblate_end"] = ends
        info.setdefault("oblate_end", {}).update(
            method="pole contact (z_N = z_0 on the oblate) below the v where the contact "
            "stops cutting the first pass, the oblate's fold above (a jump in r there)",
            start_location=start["oblate_end"],
        )
    return pieces, info

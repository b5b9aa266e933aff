r"""Mirror-asymmetric ring states: the branches that leave the symmetric ring branches at
their antisymmetric branch points, and relaxation off the mirror symmetry.

Branch points.  Along a symmetric branch of :func:`vesicle.ring_branches.compute` the
largest antisymmetric growth rate of the ring's model crosses zero at a located point r*:
there F_x of the whole space has a null vector in the antisymmetric sector (the mirror
maps of :func:`vesicle.mirror.mirror_maps`), and a branch of asymmetric states
bifurcates.  :func:`asymmetric_branches` solves the symmetric state at r*, lifts it into
the whole space (:meth:`vesicle.mirror.FilamentSystem.lift_point`), leaves it along that
null vector (:func:`vesicle.continuation.switch_branch`, the engine the rod's one-tube
branch uses) and follows the new branch in r through its folds, with the stability of
every mode at every point (:func:`vesicle.mirror.linear_stability`, the whole pencil: the
state has no mirror symmetry) and the zeros of the largest growth rate and of the ring
force located.  One half of the pitchfork is followed; the other is its mirror image.

Measures of an asymmetric state (:func:`measures`), all with the fourth-order rules of
:class:`vesicle.geometry.Geometry`:

``area_fraction_below``
    the membrane's area below the ring (nodes 0..N/2) over the whole, the trapezoid rule
    of 2πρg with the pole corrections of the odd quadrature and the Euler–Maclaurin
    correction at the ring's node;
``centroid_height``
    the area-weighted mean z, ∫z dA/A, above the ring's plane z_{N/2};
``ring_arclength_fraction``
    the meridian's arclength below the ring over its length (the trapezoid rule of g with
    the Euler–Maclaurin correction at the ring's node; g is even at the poles).

Relaxation (:func:`relax_asymmetric`): from the prolate and the oblate at r, each kicked
along its least stable antisymmetric mode (:func:`vesicle.mirror.least_stable_mode`), the
time-accurate dynamics for :data:`RELAX_PERIODS` e-folding times of that mode, then the
pseudo-transient solver to the steady state, and, if that steady state is unstable by
its second variation (Newton's method finds saddles too), the same again from it along
its least stable mode
(:data:`RELAX_AGAIN` times at most); the lower of the two states reached.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
import xarray as xr

from . import branch_file, ring, ring_models
from .continuation import CALLBACK_ERRORS, null_vector, switch_branch
from .dynamics import Problem
from .errors import ParameterError, check_choice, check_range
from .gauge import DEFAULT as DEFAULT_GAUGE
from .gauge import RING as RING_GAUGE
from .gauge import Gauge
from .geometry import Contour, Geometry
from .io import provenance, var
from .mirror import STABILITY_CACHE, least_stable_mode
from .second_variation import second_variation
from .solvers import Result, fast
from .units import FORCE_UNIT, UNITS

__all__ = [
    "RELAX_KICK",
    "RELAX_PERIODS",
    "asymmetric_branches",
    "asymmetric_points",
    "measures",
    "relax_asymmetric",
    "symmetric_state",
]

#: largest node displacement of the kick along the least stable antisymmetric mode
RELAX_KICK = 0.02

#: e-folding times of that mode the time-accurate phase of a relaxation lasts
RELAX_PERIODS = 8.0

#: time steps of that phase
RELAX_STEPS = 200

#: relaxations continued from an unstable steady state reached, at most
RELAX_AGAIN = 3

#: step budget of the pseudo-transient phase of a relaxation: it starts at the
#: time-accurate phase's step, and its step control needs some 500 steps to grow that
#: step to Newton's (measured at N = 24 and 60 from the oblate at v = 0.8, r = 1)
RELAX_STEADY_STEPS = 4000

#: W-distance of the first point of a switched branch from its branch point
SWITCH_AMPLITUDE = 0.02

#: a zero of the growth rate this close in r to a fold of its branch is at the fold
AT_FOLD = 1e-5

#: corrector iterations the step control of an asymmetric branch aims at
ASYMMETRIC_NEWTON = 5


def measures(geo: Geometry) -> dict[str, float]:
    """Where the ring sits on a state and how asymmetric it is (module docstring): the
    area fraction below the ring, the centroid's height above the ring's plane, the
    arclength fraction below the ring, max |ρ_i − ρ_{N−i}| and the pole distance."""
    n = geo.n
    m = ring_models.ring_node(n)
    w = geo.ops.w
    f = geo.rho * geo.g
    f_u = geo.rho_u[m] * geo.g[m] + geo.rho[m] * geo.g_u[m]
    below = 2.0 * math.pi * (float(w[:m] @ f[:m]) + 0.5 * f[m] - f_u / 12.0)
    area = geo.area
    z_mean = 2.0 * math.pi * float(w @ (f * geo.z)) / area
    t = 0.5 * (geo.g[1:] + geo.g[:-1])
    s_below = float(np.sum(t[:m])) - geo.g_u[m] / 12.0
    length = float(np.sum(t))
    return {
        "area_fraction_below": below / area,
        "centroid_height": z_mean - float(geo.z[m]),
        "ring_arclength_fraction": s_below / length,
        "asymmetry": float(np.max(np.abs(geo.rho - geo.rho[::-1]))),
        "pole_distance": geo.pole_distance,
    }


# ----------------------------------------------------------------------------------------
# relaxation off the mirror symmetry
# ----------------------------------------------------------------------------------------
def _relax_from(
    sym: Result, kick: float, tol: float, max_wall: float, parity: int = -1
) -> tuple[Result, float]:
    """The state reached from ``sym`` kicked along its least stable mode (of the
    antisymmetric sector, or of all modes with ``parity`` 0) (module docstring), and that
    mode's growth rate."""
    mode = least_stable_mode(sym, parity)
    c = sym.contour
    start = Contour(c.rho + kick * mode.rho, c.z + kick * mode.z)
    lam = {k: v + kick * mode.multipliers.get(k, 0.0) for k, v in sym.multipliers.items()}
    t_end = RELAX_PERIODS / max(abs(mode.rate), 1.0)
    dt = t_end / RELAX_STEPS
    t0 = time.perf_counter()
    run = fast(
        sym.problem,
        start,
        multipliers=lam,
        dt_fixed=dt,
        max_time=t_end,
        stop_at_tol=False,
        max_wall=max_wall,
    )
    left = max(max_wall - (time.perf_counter() - t0), 1.0)
    out = fast(
        sym.problem,
        run.contour,
        multipliers=run.multipliers,
        dt0=dt,
        tol=tol,
        max_steps=RELAX_STEADY_STEPS,
        max_wall=left,
    )
    out.sim_time += run.sim_time
    out.steps += run.steps
    out.wall_time += run.wall_time
    return out, mode.rate


def relax_asymmetric(
    problem: Problem,
    n: int = 120,
    *,
    tol: float = 1e-8,
    max_wall: float = 600.0,
    kick: float = RELAX_KICK,
) -> tuple[Result, list[dict]]:
    """The lowest state reached without mirror symmetry at ``problem.ring`` from the
    prolate and from the oblate (module docstring).

    Returns
    -------
    (Result, starts)
        the lowest converged state (status ``not_converged`` if neither converged), and
        per start (``from``: prolate, oblate) the symmetric state's energy and least stable
        antisymmetric rate and the reached state's status, energy, largest growth rate
        and ``stable`` flag by its second variation (1, 0; −1 if not converged) and
        :func:`measures`.
    """
    if problem.ring is None:
        raise ParameterError("ring", None, "the asymmetric relaxation needs a ring radius r")
    check_range("kick", kick, 0.0, 0.5, lo_open=True)
    t0 = time.perf_counter()
    starts, best = [], None
    for init in ring.BRANCHES:
        left = max(max_wall - (time.perf_counter() - t0), 1.0)
        sym = ring.relax_ring(problem, init=init, n=n, tol=tol, max_wall=left)
        row: dict = {"from": init, "symmetric_status": sym.status}
        if sym.status != "converged":
            starts.append(row)
            continue
        left = max(max_wall - (time.perf_counter() - t0), 1.0)
        out, rate = _relax_from(sym, kick, tol, left)
        # Newton's method ends the relaxation on the nearest steady state: if that is
        # unstable, the dynamics goes on from it along its least stable mode
        sv = second_variation(out, sectors=False) if out.converged else None
        for _ in range(RELAX_AGAIN):
            if sv is None or sv.growth_rate <= 0.0:
                break
            left = max(max_wall - (time.perf_counter() - t0), 1.0)
            out = _relax_from(out, kick, tol, left, parity=0)[0]
            sv = second_variation(out, sectors=False) if out.converged else None
        row.update(
            symmetric_energy=sym.energy,
            symmetric_growth_rate_antisymmetric=rate,
            status=out.status,
            energy=out.energy,
            growth_rate=sv.growth_rate if sv is not None else math.nan,
            stable=sv.stable if sv is not None else -1,
            force=out.multipliers.get("ring_force", math.nan) / FORCE_UNIT,
            **measures(out.geometry),
        )
        starts.append(row)
        if out.converged and (best is None or out.energy < best[0].energy):
            best = (out, init)
    if best is None:
        res = ring.free_shape(problem.v, "prolate", n, gauge=problem.gauge)
        res.problem = problem
        res.status = "not_converged"
        res.message = "no start relaxed to a converged state"
        return res, starts
    res, init = best
    res.message = f"reached from the {init}"
    res.wall_time = time.perf_counter() - t0
    return res, starts


# ----------------------------------------------------------------------------------------
# the asymmetric branches
# ----------------------------------------------------------------------------------------
class _AsymmetricSystem(ring._RingSystem):
    """The whole-space ring system, whose points also store :func:`measures` and whose
    stability is the second variation's (:func:`vesicle.second_variation.second_variation`:
    on an asymmetric state it is the linearised dynamics', whose pencil would need the
    tie's dense derivative, :meth:`vesicle.ring_models.RingRows.tie_derivative`)."""

    def stability(self, x: np.ndarray, lam: float, parities: tuple[int, ...] = (0,)):
        """The second variation of the whole space at x, λ (``parities`` is not used: a
        state without mirror symmetry has one sector), cached."""
        key = np.append(x, lam).tobytes()
        if key not in self._stab:
            try:
                st = second_variation(self.result(x, lam), sectors=False)
            except CALLBACK_ERRORS:
                st = None
            if len(self._stab) >= STABILITY_CACHE:
                self._stab.pop(next(iter(self._stab)))
            self._stab[key] = st
        return self._stab[key]

    def scalars(self, geo: Geometry, lam: dict) -> dict[str, float]:
        out = super().scalars(geo, lam)
        out.update(measures(geo))
        out["ring_slip"] = float(lam.get(ring_models.SLIP, 0.0))
        return out


def symmetric_state(
    ds: xr.Dataset, source: str, r: float, segment: int = 0, gauge: Gauge | None = None
) -> Result | None:
    """The symmetric state at exactly ring radius ``r`` on one segment of the branch
    ``source`` (``prolate``, ``oblate``) of a ring branch file
    (:func:`vesicle.ring_branches.compute`): Newton's method at fixed r from the stored
    state of that segment nearest in r (its ring model's system on ``gauge``, by default
    the one the file names); None if it does not converge or the segment's stored states
    do not reach r."""
    idx = branch_file.select(ds, source)
    idx = idx[ds["segment"].values[idx] == int(segment)]
    if idx.size == 0:
        return None
    rr = ds["r"].values[idx]
    if not rr.min() - 1e-12 <= r <= rr.max() + 1e-12:
        return None
    # the two stored states of the segment around r (r is monotone on a segment), the
    # start interpolated linearly between them
    order = idx[np.argsort(rr)]
    rs = ds["r"].values[order]
    k = int(np.clip(np.searchsorted(rs, r), 1, order.size - 1)) if order.size > 1 else 0
    a, b = int(order[max(k - 1, 0)]), int(order[k])
    theta = 0.0 if rs[k] == rs[max(k - 1, 0)] else (r - rs[k - 1]) / (rs[k] - rs[k - 1])
    sa, sb = branch_file.state(ds, a), branch_file.state(ds, b)
    rho = (1 - theta) * sa[0] + theta * sb[0]
    z = (1 - theta) * sa[1] + theta * sb[1]
    lam = {
        key: (1 - theta) * sa[2].get(src, 0.0) + theta * sb[2].get(src, 0.0)
        for key, src in (("ring_force", "force"), ("sigma", "sigma"), ("pressure", "pressure"))
    }
    sysr = _system(ds, gauge=gauge)
    x = sysr.solve_at(sysr.pack(rho, z, lam), float(r))
    if x is None:  # next to a fold Newton's method at fixed r may not converge: continue
        x = _continued_to(sysr, ds, a if abs(theta) < 0.5 else b, float(r))
    return None if x is None else sysr.result(x, float(r))


def _continued_to(sysr, ds: xr.Dataset, i: int, r: float) -> np.ndarray | None:
    """The state at r by pseudo-arclength continuation from the stored state ``i`` (its
    segment's side of a fold), stopped at r."""
    from .continuation import continue_branch

    rho, z, lam = branch_file.state(ds, i)
    lam = {"ring_force": lam.get("force", 0.0), "sigma": lam["sigma"], "pressure": lam["pressure"]}
    r_i = float(ds["r"].values[i])
    if abs(r_i - r) < 1e-14:
        return sysr.solve_at(sysr.pack(rho, z, lam), r)
    settings = sysr.settings(
        direction=1 if r > r_i else -1,
        targets=(r,),
        stop_at=("target",),
        max_steps=200,
        detect_folds=False,
    )
    b = continue_branch(sysr.system, sysr.pack(rho, z, lam), r_i, settings)
    hits = [q for q in b.special if q.kind == "target" and abs(q.lam - r) < 1e-12]
    return hits[0].x if hits else None


def _cached_system(cls, v, n, tol, gauge, c0, model, sector):
    return cls(v, n, tol, gauge, c0, ring_model=model, sector=sector)


def _system(ds: xr.Dataset, sector: str = "symmetric", cls=None, gauge: Gauge | None = None):
    """The ring's continuation system of a branch file (its v, N, tol, c0 and model) on
    ``gauge`` (default: equal chords unless the file names the adaptive gauge)."""
    cls = cls or ring._RingSystem
    if gauge is None:
        label = str(ds.attrs.get("gauge", "equal"))
        gauge = RING_GAUGE if "equal" in label else DEFAULT_GAUGE
    if cls is ring._RingSystem:
        return _cached_system(
            cls,
            float(ds.attrs["v"]),
            int(ds.attrs["N"]),
            float(ds.attrs["tol"]),
            gauge,
            float(ds.attrs.get("c0", 0.0)),
            str(ds.attrs.get("ring_model", ring_models.DEFAULT)),
            sector,
        )
    return cls(
        float(ds.attrs["v"]),
        int(ds.attrs["N"]),
        float(ds.attrs["tol"]),
        gauge,
        float(ds.attrs.get("c0", 0.0)),
        ring_model=str(ds.attrs.get("ring_model", ring_models.DEFAULT)),
        sector=sector,
    )


def _branch_points(ds: xr.Dataset, source: str) -> list[tuple[float, int, int]]:
    """(r, segment, stored index) of the located zeros of the antisymmetric growth rate
    on the branch ``source`` of a ring branch file."""
    out = []
    for i in branch_file.select(ds, source, "zero", "growth_antisymmetric"):
        if str(ds["locate_status"].values[i]) == "located":
            out.append((float(ds["r"].values[i]), int(ds["segment"].values[i]), int(i)))
    return out


def _follow(sym, full, res: Result, r_bp: float, lo: float, hi: float, max_points: int):
    """The switched branch at the branch point ``res`` (r = r_bp)."""
    p_sym = sym.point_at(sym.x_of(res), r_bp)
    if p_sym is None:
        return None, "the symmetric state at the branch point did not converge"
    p = full.lift_point(sym, p_sym)
    phi = null_vector(p.jac, full.qy_anti, full.qe_anti)
    # the Newton Jacobian of a tied ring off the mirror symmetry holds the gauge's share
    # of the tie fixed (vesicle.ring_models.RingRows): the corrector converges linearly,
    # fast, in about four iterations, which the step control is told to expect
    settings = replace(
        full.settings(
            lam_min=lo,
            lam_max=hi,
            detect_folds=True,
            detect_branch_points=False,
            max_steps=max_points,
        ),
        target_newton=ASYMMETRIC_NEWTON,
        max_newton=2 * ASYMMETRIC_NEWTON,
    )
    tests = {"growth": full.rate_test("growth_rate"), "force": full.tests()["force"]}
    branch = switch_branch(
        full.system,
        p,
        settings,
        amplitude=SWITCH_AMPLITUDE,
        phi=phi,
        tests=tests,
        check=full.check,
        reduce=full.reduce,
    )
    return branch, ""


#: the scalars of a point of an asymmetric branch: (name, unit kind, long name)
_POINT_VARS = (
    ("energy", "energy", "bending energy (Eq. 1)"),
    ("force", "force", "ring force f = F R0/(4 pi kappa), multiplier"),
    ("ring_slip", "1", "multiplier of the ring's position constraint (the tie's force)"),
    ("sigma", "tension", "surface tension (multiplier)"),
    ("pressure", "pressure", "pressure (multiplier)"),
    ("pole_distance", "length", "z_N - z_0"),
    ("area_fraction_below", "1", "membrane area below the ring over the whole"),
    ("centroid_height", "length", "area-weighted mean z above the ring's plane"),
    ("ring_arclength_fraction", "1", "meridian arclength below the ring over its length"),
    ("asymmetry", "length", "max |rho_i - rho_(N-i)|"),
    ("growth_rate", "kappa/(eta R0^4)", "largest growth rate of all modes"),
    ("stable", "1", "linear stability, every mode (1 stable, 0 unstable, -1 unknown)"),
)


def asymmetric_branches(
    v: float,
    init: str = "prolate",
    n: int = 120,
    *,
    ring_model: str = ring_models.DEFAULT,
    c0: float = 0.0,
    branches: xr.Dataset | None = None,
    tol: float = 1e-8,
    max_points: int = 400,
    max_wall: float = 1800.0,
    gauge: Gauge = RING_GAUGE,
) -> xr.Dataset:
    """The mirror-asymmetric branches that bifurcate from the symmetric branch of
    ``init`` at reduced volume ``v`` (module docstring), one per located antisymmetric
    branch point, each followed in r (between max(r_min, 0.02) and r_max) through its
    folds with its stability.

    Parameters
    ----------
    branches : the ring's branch file (:func:`vesicle.ring_branches.compute` with the same
        v, N, c0, model and gauge), computed (for ``init`` only) if not given.

    Returns
    -------
    xarray.Dataset
        dims ``point`` (every branch's points, in the order followed), ``s`` (node index /
        N), ``branch`` and ``special``: per point ``branch_index``, ``r``, ``arclength``,
        the scalars of :data:`_POINT_VARS` and the shape ``rho``, ``z``; per branch
        ``branch_point_r``, ``branch_point_segment``, ``end_status``, ``end_reason``;
        per special point (folds, zeros of the largest growth rate and of the force,
        bounds) ``special_branch``, ``special_kind``, ``special_name``, ``special_status``,
        ``special_r``, ``special_energy``, ``special_force``, ``special_growth_rate``;
        attrs: provenance, ``ring_model``, ``v``, ``N``, ``c0``, ``init``.
    """
    from . import ring_branches

    t_start = time.perf_counter()
    ring_model = ring_models.check_model(ring_model)
    init = check_choice("init", init, ring.BRANCHES)
    if branches is None:
        branches = ring_branches.compute(
            v,
            n=n,
            tol=tol,
            gauge=gauge,
            c0=c0,
            inits=(init,),
            max_wall=max_wall,
            ring_model=ring_model,
        )
    if str(branches.attrs.get("ring_model", ring_models.DEFAULT)) != ring_model:
        raise ParameterError(
            "branches", branches.attrs.get("ring_model"), f"must be a {ring_model} branch file"
        )
    v, n = float(branches.attrs["v"]), int(branches.attrs["N"])
    c0 = float(branches.attrs.get("c0", 0.0))
    lo, hi = float(branches.attrs["r_lo"]), float(branches.attrs["r_hi"])
    sym = _system(branches, gauge=gauge)
    full = _system(branches, "full", _AsymmetricSystem, gauge=gauge)
    full.stability_on = True
    full.deadline = t_start + max_wall
    rows, specials, per_branch = [], [], []
    for k, (r_bp, segment, i) in enumerate(_branch_points(branches, init)):
        rho, z, lam = branch_file.state(branches, i)
        lam = {
            "ring_force": lam.get("force", 0.0),
            "sigma": lam["sigma"],
            "pressure": lam["pressure"],
        }
        res = sym.result(sym.pack(rho, z, lam), r_bp)
        branch, why = _follow(sym, full, res, r_bp, lo, hi, max_points)
        if branch is None or branch.lam.size == 0:
            per_branch.append((r_bp, segment, "start_failed", why or branch.message))
            continue
        per_branch.append((r_bp, segment, branch.status, branch.message))
        for j in range(branch.lam.size):
            rows.append((k, float(branch.lam[j]), float(branch.s[j]), branch.x[j], j, branch))
        for q in branch.special:
            red = full.reduce(q.x, q.lam)
            specials.append(
                {
                    "branch": k,
                    "kind": q.kind,
                    "name": q.name or "",
                    "status": q.status,
                    "r": float(q.lam),
                    "energy": red.get("energy", math.nan),
                    "force": red.get("force", math.nan),
                    "growth_rate": q.tests.get("growth", math.nan),
                }
            )
    npt = len(rows)
    num = {name: np.full(npt, np.nan) for name, _, _ in _POINT_VARS}
    rho = np.full((npt, n + 1), np.nan)
    zz = np.full((npt, n + 1), np.nan)
    for i, (_, _, _, x, j, branch) in enumerate(rows):
        for name in num:
            if name in branch.reduced:
                num[name][i] = branch.reduced[name][j]
        rho[i], zz[i], _ = full.unpack(x)
    dims, sdim, bdim = ("point",), ("special",), ("branch",)

    def col(key, dtype=float):
        return np.array([o[key] for o in specials], dtype=dtype)

    def column(values, dtype=float):
        return np.array(values, dtype=dtype)

    data = {
        "branch_index": var(column([r[0] for r in rows], np.int16), dims, "1", "branch"),
        "r": var(column([r[1] for r in rows]), dims, "length", "ring radius"),
        "arclength": var(
            column([r[2] for r in rows]), dims, "1", "continuation arclength from the branch point"
        ),
        "rho": var(rho, ("point", "s"), "length", "distance from the symmetry axis"),
        "z": var(zz, ("point", "s"), "length", "height along the symmetry axis"),
        "branch_point_r": var(
            column([b[0] for b in per_branch]), bdim, "length", "ring radius of the branch point"
        ),
        "branch_point_segment": var(
            column([b[1] for b in per_branch], np.int8),
            bdim,
            "1",
            "segment of the symmetric branch the branch point is on",
        ),
        "end_status": var(column([b[2] for b in per_branch], object), bdim, "1", "why it ended"),
        "end_reason": var(column([b[3] for b in per_branch], object), bdim, "1", "the message"),
        "special_branch": var(col("branch", np.int16), sdim, "1", "branch of the special point"),
        "special_kind": var(col("kind", object), sdim, "1", "fold, zero (of a test), bound"),
        "special_name": var(col("name", object), sdim, "1", "test of a zero: growth, force"),
        "special_status": var(col("status", object), sdim, "1", "located or not_located"),
        "special_r": var(col("r"), sdim, "length", "ring radius of the special point"),
        "special_energy": var(col("energy"), sdim, "energy", "bending energy there"),
        "special_force": var(col("force"), sdim, "force", "ring force f there"),
        "special_growth_rate": var(
            col("growth_rate"), sdim, "kappa/(eta R0^4)", "largest growth rate there"
        ),
    }
    for name, kind, long_name in _POINT_VARS:
        data[name] = var(num[name], dims, UNITS.get(kind, kind), long_name)
    ds = xr.Dataset(
        data,
        coords={
            "point": var(np.arange(npt), "point", "1", "index along the branches"),
            "s": var(np.arange(n + 1) / n, "s", "1", "relative arclength s/L (node index / N)"),
            "branch": var(np.arange(len(per_branch)), "branch", "1", "index of the branch"),
            "special": var(np.arange(len(specials)), "special", "1", "index of the special point"),
        },
    )
    ds.attrs.update(
        provenance(
            family="ring",
            N=n,
            tol=tol,
            v=v,
            c0=c0,
            init=init,
            ring_model=ring_model,
            gauge=str(branches.attrs.get("gauge", gauge.label())),
            method="switch_branch at the antisymmetric branch points, pseudo-arclength in r",
            r_lo=lo,
            r_hi=hi,
            switch_amplitude=SWITCH_AMPLITUDE,
            wall_time_total=time.perf_counter() - t_start,
        )
    )
    return ds


def asymmetric_points(ds: xr.Dataset) -> list[dict]:
    """The special points of the asymmetric branches of :func:`asymmetric_branches`, per
    branch (JSON-ready): its branch point (r, segment of the symmetric branch), the range
    of r it covers, why it ended, and its folds, stability changes (zeros of the largest
    growth rate, with the side of r where the branch is unstable) and force zeros."""
    out = []
    for k in range(ds.sizes.get("branch", 0)):
        sel = np.flatnonzero(ds["branch_index"].values == k)
        r = ds["r"].values[sel]
        specials = []
        for j in np.flatnonzero(ds["special_branch"].values == k):
            row = {
                "kind": str(ds["special_kind"].values[j]),
                "name": str(ds["special_name"].values[j]) or None,
                "status": str(ds["special_status"].values[j]),
                "r": _num(ds["special_r"].values[j]),
                "energy": _num(ds["special_energy"].values[j]),
                "force": _num(ds["special_force"].values[j]),
                "growth_rate": _num(ds["special_growth_rate"].values[j]),
            }
            if row["kind"] == "zero" and row["name"] == "growth":
                r0 = float(ds["special_r"].values[j])
                folds = ds["special_r"].values[
                    (ds["special_branch"].values == k) & (ds["special_kind"].values == "fold")
                ]
                at_fold = bool(np.any(np.abs(folds - r0) < AT_FOLD))
                row["unstable"] = "at the fold" if at_fold else _unstable_side(ds, sel, r0)
            specials.append(row)
        out.append(
            {
                "branch_point_r": _num(ds["branch_point_r"].values[k]),
                "branch_point_segment": int(ds["branch_point_segment"].values[k]),
                "r_range": [_num(r.min()), _num(r.max())] if r.size else None,
                "points": int(sel.size),
                "end_status": str(ds["end_status"].values[k]),
                "end_reason": str(ds["end_reason"].values[k]),
                "special_points": specials,
            }
        )
    return out


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _unstable_side(ds: xr.Dataset, sel: np.ndarray, r0: float) -> str | None:
    """On which side of r0 the largest growth rate of a branch is positive, from the
    stored points next to the zero (None if they do not say)."""
    r = ds["r"].values[sel]
    g = ds["growth_rate"].values[sel]
    i = int(np.argmin(np.abs(r - r0)))
    for a, b in ((i - 1, i), (i, i + 1)):
        if a >= 0 and b < sel.size and (r[a] - r0) * (r[b] - r0) < 0:
            if not (math.isfinite(g[a]) and math.isfinite(g[b])):
                return None
            return "above" if (g[b] - g[a]) * (r[b] - r[a]) > 0 else "below"
    return None


def lowest_state(ds: xr.Dataset, r: float) -> dict | None:
    """The lowest-energy point of the asymmetric branches of ``ds`` within 1e-9 of ring
    radius ``r`` (a bound or target the run solved exactly), or None."""
    sel = np.flatnonzero(np.abs(ds["r"].values - r) < 1e-9)
    if sel.size == 0:
        return None
    i = int(sel[np.argmin(ds["energy"].values[sel])])
    return {name: float(ds[name].values[i]) for name, _, _ in _POINT_VARS}

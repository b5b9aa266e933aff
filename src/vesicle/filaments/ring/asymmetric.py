r"""Mirror-asymmetric ring states: the branches that leave the symmetric ring branches at
their antisymmetric branch points, and relaxation off the mirror symmetry.

Branch points.  Along a symmetric branch of :func:`vesicle.filaments.ring.branches.compute` the
largest antisymmetric growth rate of the ring's model crosses zero at a located point r*:
there F_x of the whole space has a null vector in the antisymmetric sector (the mirror
maps of :func:`vesicle.solvers.sectors.mirror_maps`), and a branch of asymmetric states
bifurcates.  :func:`asymmetric_branches` solves the symmetric state at r*, lifts it into
the whole space (:meth:`vesicle.filaments.system.FilamentSystem.lift_point`), leaves it along that
null vector (:func:`vesicle.numerics.continuation.switch_branch`, the engine the rod's one-tube
branch uses) and follows the new branch in r through its folds, with the stability of
every mode at every point (the second variation of the whole space,
:func:`vesicle.solvers.second_variation.second_variation`: the state has no mirror symmetry) and
the zeros of the largest growth rate and of the ring force located.  One half of the
pitchfork is followed; the other is its mirror image.  A branch ends where it comes back
to the mirror-symmetric states: at a zero of the test ``symmetric``, the centroid height
above the ring's plane (odd under the mirror), with an asymmetry below :data:`BACK` of its
first point's (a zero at an asymmetric state, its centroid in the ring's plane, is
passed): at another branch point, so that it joins the two, or at its own, the two halves
of a closed loop.

Measures of an asymmetric state (:func:`measures`), all with the fourth-order rules of
:class:`vesicle.model.geometry.Geometry`:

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
along its least stable antisymmetric mode (:func:`vesicle.solvers.sectors.least_stable_mode`), the
time-accurate dynamics for :data:`RELAX_PERIODS` e-folding times of that mode, then the
pseudo-transient solver to the steady state, and, if that steady state is unstable by
its second variation (Newton's method finds saddles too), the same again from it along
its least stable mode
(:data:`RELAX_AGAIN` times at most); the lower of the two states reached.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import replace

import numpy as np
import xarray as xr

from vesicle.errors import ParameterError, check_choice, check_range
from vesicle.filaments import branch_file, ring
from vesicle.filaments.rod import asymmetry as mirror_asymmetry
from vesicle.filaments.system import STABILITY_CACHE
from vesicle.model import ring_models
from vesicle.model.datasets import provenance
from vesicle.model.dynamics import Problem
from vesicle.model.gauge import DEFAULT as DEFAULT_GAUGE
from vesicle.model.gauge import RING as RING_GAUGE
from vesicle.model.gauge import Gauge
from vesicle.model.geometry import Contour, Geometry
from vesicle.model.units import FORCE_UNIT
from vesicle.numerics.continuation import (
    CALLBACK_ERRORS,
    Branch,
    continue_branch,
    null_vector,
    switch_branch,
)
from vesicle.solvers.integrators import Result, fast
from vesicle.solvers.second_variation import second_variation
from vesicle.solvers.sectors import least_stable_mode

__all__ = [
    "RELAX_KICK",
    "RELAX_PERIODS",
    "SCALARS",
    "SOURCE",
    "asymmetric_branches",
    "asymmetric_points",
    "asymmetric_rows",
    "branch_attrs",
    "lowest_state",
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

#: continuation points of one asymmetric branch, at most
MAX_POINTS = 400

#: a branch has come back to the mirror-symmetric states where its centroid crosses the
#: ring's plane with an asymmetry below this fraction of its first point's
BACK = 0.5

#: zeros of the centroid height at asymmetric states passed, at most, on one branch
PASSES = 4


#: a zero of the growth rate this close in r to a fold of its branch is at the fold
AT_FOLD = 1e-5

#: corrector iterations the step control of an asymmetric branch aims at
ASYMMETRIC_NEWTON = 5


def measures(geo: Geometry) -> dict[str, float]:
    """Where the ring sits on a state and how asymmetric it is (module docstring): the
    area fraction below the ring, the centroid's height above the ring's plane, the
    arclength fraction below the ring, the mirror asymmetry of
    :func:`vesicle.filaments.rod.asymmetry`
    (rms node-to-mirror-node distance over the pole distance) and the pole distance."""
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
        "asymmetry": mirror_asymmetry(geo),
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
    stability is the second variation's (:func:`vesicle.solvers.second_variation.second_variation`:
    on an asymmetric state it is the linearised dynamics', whose pencil would need the
    tie's dense derivative, :meth:`vesicle.model.ring_models.RingRows.tie_derivative`).

    A sliding ring's row is its tangential balance −F t_ρ(m) = 0
    (:meth:`vesicle.model.ring_models.RingRows.balanced`), not t_ρ(m) = 0: its antisymmetric
    branch points are the force-free states of the symmetric branches, where its
    position has no stiffness, and the branch that leaves one is the force-free shape
    with the ring on a parallel off the equator (F = 0, the energy the force-free one's),
    which the row t_ρ(m) = 0 excludes (there the steady equations are regular: no
    branch to switch onto)."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        if self.ring_model == "sliding":
            self.sysm.ring.balanced()

    def stability(self, x: np.ndarray, lam: float, parities: tuple[int, ...] = (0,)):
        """The second variation of the whole space at x, λ (``parities`` is not used: a
        state without mirror symmetry has one sector), cached."""
        key = np.append(x, lam).tobytes()
        if key not in self._stab:
            try:
                jac = self.full_jacobian(x, lam)  # the point's, already computed
                st = second_variation(self.result(x, lam), sectors=False, jac=jac)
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
    (:func:`vesicle.filaments.ring.branches.compute`), the folds that end it included: Newton's
    method at fixed r from the stored state of that segment nearest in r (its ring
    model's system on ``gauge``, by default the one the file names); None if it does not
    converge or the segment's stored states do not reach r."""
    idx = _segment_states(ds, source, int(segment))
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
    # next to a fold Newton's method at fixed r may not converge: start from the fold's
    # parabola, else continue to r from the nearer stored state, else from the other
    r_all = ds["r"].values
    folds = r_all[idx[ds["kind"].values[idx].astype(str) == "fold"]]
    for f, o in ((a, b), (b, a)):
        if x is None and f != o and np.any(np.abs(folds - r_all[f]) < 1e-12):
            x = _next_to_fold(sysr, ds, f, o, float(r))
    for i in (a, b) if abs(theta) < 0.5 else (b, a):
        if x is None:
            x = _continued_to(sysr, ds, i, float(r))
    return None if x is None else sysr.result(x, float(r))


def _segment_states(ds: xr.Dataset, source: str, segment: int) -> np.ndarray:
    """The stored states of one segment of a symmetric branch and the folds that end it:
    a fold lies between two segments and is stored with either, so it belongs to the
    segments of the states next to it along the arclength."""
    idx = branch_file.select(ds, source)
    seg = ds["segment"].values[idx]
    fold = ds["kind"].values[idx].astype(str) == "fold"
    s = ds["arclength"].values[idx]
    others = ~fold & np.isfinite(s)
    s_o, seg_o = s[others], seg[others]
    keep = seg == segment
    for j in np.flatnonzero(fold):
        before = seg_o[s_o < s[j]]
        after = seg_o[s_o > s[j]]
        near = {int(before[-1])} if before.size else set()
        near |= {int(after[0])} if after.size else set()
        keep[j] = segment in near
    return idx[keep]


def _stored_x(sysr, ds: xr.Dataset, i: int) -> np.ndarray:
    rho, z, lam = branch_file.state(ds, i)
    lam = {"ring_force": lam.get("force", 0.0), "sigma": lam["sigma"], "pressure": lam["pressure"]}
    return sysr.pack(rho, z, lam)


def _next_to_fold(sysr, ds: xr.Dataset, fold: int, other: int, r: float) -> np.ndarray | None:
    """The state at r on the side of the fold ``fold`` where the stored state ``other``
    lies: Newton's method at fixed r from the fold's parabola, x_f + σ t with t the fold's
    tangent (towards ``other``) and σ = √(|r − r_f|/κ), κ = |r_o − r_f|/Δs² from the two
    stored states (Newton's basin at fixed r shrinks like σ there, the parabola's error
    like σ²; the tangent and the stored arclength are both in the continuation's
    W-norm)."""
    r_f, r_o = float(ds["r"].values[fold]), float(ds["r"].values[other])
    d_s = float(ds["arclength"].values[other] - ds["arclength"].values[fold])
    if not (d_s != 0.0 and (r_o - r_f) * (r - r_f) > 0.0 and abs(r - r_f) < abs(r_o - r_f)):
        return None
    x_f, x_o = _stored_x(sysr, ds, fold), _stored_x(sysr, ds, other)
    p = sysr.point_at(x_f, r_f)
    if p is None:
        return None
    t_x = p.tangent[:-1]
    sign = 1.0 if float(np.dot(t_x, x_o - x_f)) >= 0.0 else -1.0
    kappa = abs(r_o - r_f) / d_s**2
    sigma = math.sqrt(abs(r - r_f) / kappa)
    return sysr.solve_at(x_f + sign * sigma * t_x, r)


def _continued_to(sysr, ds: xr.Dataset, i: int, r: float) -> np.ndarray | None:
    """The state at r by pseudo-arclength continuation from the stored state ``i`` (its
    segment's side of a fold), stopped at r."""
    from vesicle.numerics.continuation import continue_branch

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


def _centroid_test(full, offset: float = 0.0):
    """The test ``symmetric``: the centroid height above the ring's plane
    (:func:`measures`) less ``offset``.  It is odd under the mirror, so it changes sign
    where a branch passes a symmetric state (the asymmetry, even, would only touch zero
    there, between two continuation points); it may also where an asymmetric state has
    its centroid in the ring's plane, which :func:`_follow` passes."""

    def fn(p) -> float:
        rho, z, _ = full.unpack(p.x)
        return measures(Geometry(rho, z))["centroid_height"] - offset

    return fn


def _asymmetry_of(full, x: np.ndarray) -> float:
    rho, z, _ = full.unpack(x)
    return mirror_asymmetry(Geometry(rho, z))


def _joined(parts: list) -> Branch:
    """Runs of one branch, each restarted where the previous stopped, as one branch (the
    arclength continued; the stops between them left out)."""
    if len(parts) == 1:
        return parts[0]
    offsets, total = [], 0.0
    for k, b in enumerate(parts):
        offsets.append(total)
        if k + 1 < len(parts):
            total += float(b.special[-1].point.s)
    keys = sorted({key for b in parts for key in b.reduced})
    tests = sorted({key for b in parts for key in b.tests})

    def cat(get):
        return np.concatenate([np.asarray(get(b)) for b in parts])

    special = []
    for k, (b, off) in enumerate(zip(parts, offsets)):
        mine = b.special[:-1] if k + 1 < len(parts) else b.special
        special += [replace(q, point=replace(q.point, s=q.point.s + off)) for q in mine]
    last = parts[-1]
    return Branch(
        lam=cat(lambda b: b.lam),
        s=np.concatenate([b.s + off for b, off in zip(parts, offsets)]),
        tangent_lam=cat(lambda b: b.tangent_lam),
        newton=cat(lambda b: b.newton),
        orientation=cat(lambda b: b.orientation),
        x=np.concatenate([b.x for b in parts]),
        reduced={
            key: cat(lambda b, key=key: b.reduced.get(key, np.full(b.lam.size, np.nan)))
            for key in keys
        },
        tests={
            key: cat(lambda b, key=key: b.tests.get(key, np.full(b.lam.size, np.nan)))
            for key in tests
        },
        special=special,
        status=last.status,
        message=last.message,
        rejected=sum(b.rejected for b in parts),
        last=last.last,
        tangent=np.concatenate([b.tangent for b in parts]) if last.tangent is not None else None,
    )


def _follow(sym, full, res: Result, r_bp: float, lo: float, hi: float, max_points: int, targets=()):
    """The switched branch at the branch point ``res`` (r = r_bp), with a state solved at
    every ring radius of ``targets`` it crosses."""
    p_sym = sym.point_at(sym.x_of(res), r_bp)
    if p_sym is None:
        return None, "the symmetric state at the branch point did not converge"
    p = full.lift_point(sym, p_sym)
    phi = null_vector(p.jac, full.qy_anti, full.qe_anti)
    # the step control aims at ASYMMETRIC_NEWTON corrector iterations: the Newton
    # Jacobian carries the tie's exact derivative (vesicle.model.ring_models.RingRows), and
    # the corrector converges in two or three
    settings = replace(
        full.settings(
            lam_min=lo,
            lam_max=hi,
            detect_folds=True,
            detect_branch_points=False,
            max_steps=max_points,
        ),
        targets=tuple(float(t) for t in targets),
        target_newton=ASYMMETRIC_NEWTON,
        max_newton=2 * ASYMMETRIC_NEWTON,
    )
    settings = replace(settings, stop_at=("symmetric",))

    def tests(offset=0.0):
        out = {
            "growth": full.rate_test("growth_rate"),
            "force": full.tests()["force"],
            "symmetric": _centroid_test(full, offset),
        }
        if full.ring_model == "sliding":
            del out["force"]  # zero on the whole branch (the force-free shape)
        return out

    branch = switch_branch(
        full.system,
        p,
        settings,
        amplitude=SWITCH_AMPLITUDE,
        phi=phi,
        tests=tests(),
        check=full.check,
        reduce=full.reduce,
    )
    if branch.lam.size == 0:
        return branch, ""
    # the centroid crosses the ring's plane: back at the symmetric states if the
    # asymmetry there is below BACK times the first point's; else go on past it
    first = _asymmetry_of(full, branch.x[0])
    parts = [branch]
    for _ in range(PASSES):
        b = parts[-1]
        stop = b.special[-1] if b.status == "stopped" and b.special else None
        if stop is None or stop.name != "symmetric":
            break
        q = stop.point
        left = max_points - sum(part.lam.size for part in parts)
        if _asymmetry_of(full, q.x) < BACK * first or left <= 0:
            break
        offset = _centroid_test(full)(q)
        more = continue_branch(
            full.system,
            q.x,
            q.lam,
            replace(settings, max_steps=left),
            tangent=q.tangent,
            tests=tests(offset),
            check=full.check,
            reduce=full.reduce,
        )
        if more.lam.size == 0:
            break
        parts.append(more)
    return _joined(parts), ""


#: the source of the asymmetric branches' states in a ring branch file
SOURCE = "asymmetric"

#: the float scalars stored for every state of an asymmetric branch (names of
#: :mod:`vesicle.model.variables`)
SCALARS = (
    "energy",
    "force",
    "ring_slip",
    "sigma",
    "pressure",
    "pole_distance",
    "area_fraction_below",
    "centroid_height",
    "ring_arclength_fraction",
    "asymmetry",
    "growth_rate",
    "branch_point_r",
)


def _asymmetric_row(full, kind, x, r, reduced, k, parent, r_bp, **extra) -> branch_file.Row:
    """One state of the asymmetric branch ``k`` (leaving the symmetric branch ``parent``
    at r = ``r_bp``) as a row of a ring branch file (:mod:`vesicle.filaments.branch_file`)."""
    rho, z, lam = full.unpack(x)
    geo = Geometry(rho, z)
    scalars = dict.fromkeys(SCALARS, math.nan)
    scalars.update(
        energy=geo.energy(full.problem.c0),
        force=float(lam.get("ring_force", 0.0)) / FORCE_UNIT,
        ring_slip=float(lam.get(ring_models.SLIP, 0.0)),
        sigma=float(lam.get("sigma", math.nan)),
        pressure=float(lam.get("pressure", math.nan)),
        pole_distance=geo.pole_distance,
        growth_rate=float(reduced.get("growth_rate", math.nan)),
        branch_point_r=float(r_bp),
    )
    scalars.update({key: val for key, val in measures(geo).items() if key in SCALARS})
    stable = reduced.get("stable", math.nan)
    ints = {
        "stable": int(stable) if math.isfinite(float(stable)) else -1,
        "parent_branch": ring.branch_code(parent),
        "asymmetric_branch": int(k),
    }
    return branch_file.Row(
        source=SOURCE,
        kind=kind,
        lam=float(r),
        rho=np.asarray(rho, float).copy(),
        z=np.asarray(z, float).copy(),
        scalars=scalars,
        ints=ints,
        **extra,
    )


def _branch_rows(full, branch, k: int, parent: str, r_bp: float) -> list[branch_file.Row]:
    """The rows of one switched branch: its steps (``step``; the last one ``bound`` if
    the run stopped at a bound of r), its located folds and zeros (of the largest
    growth rate, ``growth``, and of the force) and its states at the target radii
    (``target``); ``segment`` counts the folds passed."""
    folds = sorted(q.point.s for q in branch.special if q.kind == "fold")
    rows = []
    for j in range(branch.lam.size):
        red = {key: val[j] for key, val in branch.reduced.items()}
        s_j = float(branch.s[j])
        rows.append(
            _asymmetric_row(
                full,
                "step",
                branch.x[j],
                branch.lam[j],
                red,
                k,
                parent,
                r_bp,
                arclength=s_j,
                segment=int(np.searchsorted(folds, s_j, side="left")),
                tangent_lam=float(branch.tangent_lam[j]),
                steps=int(branch.newton[j]),
            )
        )
    for q in branch.special:
        if q.kind not in ("fold", "zero", "target"):
            continue
        p = q.point
        red = {"growth_rate": q.tests.get("growth", math.nan)}
        red["stable"] = (
            float(red["growth_rate"] <= 0.0) if math.isfinite(red["growth_rate"]) else math.nan
        )
        rows.append(
            _asymmetric_row(
                full,
                q.kind,
                p.x,
                p.lam,
                red,
                k,
                parent,
                r_bp,
                name=q.name or "",
                locate_status=q.status,
                arclength=float(p.s),
                segment=int(np.searchsorted(folds, float(p.s), side="left")),
                tangent_lam=float(p.tangent_lam),
                steps=int(p.newton),
            )
        )
    return rows


def asymmetric_rows(
    branches: xr.Dataset,
    init: str,
    *,
    first: int = 0,
    max_points: int | None = None,
    max_wall: float = 1800.0,
    gauge: Gauge | None = None,
    targets=None,
) -> tuple[list[branch_file.Row], list[dict]]:
    """The states of the asymmetric branches leaving the symmetric branch ``init`` of the
    ring branch file ``branches`` at its located antisymmetric branch points (module
    docstring), as rows of source :data:`SOURCE` numbered from ``first``, and per branch
    its description (``index``, ``from``, ``branch_point_r``, ``branch_point_segment``,
    ``end_status``, ``end_reason``); each branch is followed for ``max_points`` points at
    most (default :data:`MAX_POINTS`), with a state (kind ``target``) solved at every
    ring radius of ``targets`` it crosses (default: the branch file's ``targets``, the
    radii of the grids read from it)."""
    t_start = time.perf_counter()
    if targets is None:
        targets = branches.attrs.get("targets", "[]")
        targets = json.loads(targets) if isinstance(targets, str) else np.atleast_1d(targets)
    targets = sorted({round(float(t), 10) for t in targets})
    init = check_choice("init", init, ring.BRANCHES)
    max_points = MAX_POINTS if max_points is None else int(max_points)
    lo, hi = float(branches.attrs["r_lo"]), float(branches.attrs["r_hi"])
    sym = _system(branches, gauge=gauge)
    full = _system(branches, "full", _AsymmetricSystem, gauge=gauge)
    full.stability_on = True
    full.deadline = t_start + max_wall
    rows: list[branch_file.Row] = []
    info: list[dict] = []
    for k, (r_bp, segment, i) in enumerate(_branch_points(branches, init), start=first):
        rho, z, lam = branch_file.state(branches, i)
        lam = {
            "ring_force": lam.get("force", 0.0),
            "sigma": lam["sigma"],
            "pressure": lam["pressure"],
        }
        x_bp = sym.pack(rho, z, lam)
        res = sym.result(x_bp, r_bp)
        branch, why = _follow(sym, full, res, r_bp, lo, hi, max_points, targets)
        desc = {"index": k, "from": init, "branch_point_r": r_bp, "branch_point_segment": segment}
        if branch is None or branch.lam.size == 0:
            info.append({**desc, "end_status": "start_failed", "end_reason": why or branch.message})
            continue
        info.append({**desc, "end_status": branch.status, "end_reason": branch.message})
        start = _asymmetric_row(
            full,
            "branch_point",
            full.pack(*sym.unpack(x_bp)),
            r_bp,
            sym.stability_reduction(x_bp, r_bp),
            k,
            init,
            r_bp,
            locate_status=str(branches["locate_status"].values[i]),
            arclength=0.0,
            segment=0,
        )
        rows += [start, *_branch_rows(full, branch, k, init, r_bp)]
    return rows, info


def asymmetric_branches(
    v: float,
    init: str = "prolate",
    n: int = 120,
    *,
    ring_model: str = ring_models.DEFAULT,
    c0: float = 0.0,
    branches: xr.Dataset | None = None,
    tol: float = 1e-8,
    max_points: int | None = None,
    max_wall: float = 1800.0,
    gauge: Gauge = RING_GAUGE,
) -> xr.Dataset:
    """The mirror-asymmetric branches that bifurcate from the symmetric branch of
    ``init`` at reduced volume ``v`` (module docstring), one per located antisymmetric
    branch point, each followed in r (between max(r_min, 0.02) and r_max) through its
    folds with its stability, as a ring branch file (:mod:`vesicle.filaments.branch_file`) of the
    source :data:`SOURCE` alone (:func:`asymmetric_rows`).

    Parameters
    ----------
    branches : the ring's branch file (:func:`vesicle.filaments.ring.branches.compute` with the same
        v, N, c0, model and gauge), computed (for ``init`` only) if not given.

    Returns
    -------
    xarray.Dataset
        dims ``point`` and ``s``: per state ``source`` (asymmetric), ``kind``
        (``branch_point``: the symmetric state it leaves; ``step``; ``fold``; ``zero`` of
        the test ``growth``, the largest growth rate, or ``force``), ``r``,
        ``arclength`` from the branch point, ``segment`` (folds passed), the scalars of
        :data:`SCALARS`, ``stable``, ``parent_branch`` (the branch code of ``init``),
        ``asymmetric_branch`` (its index) and the shape; attrs: provenance,
        ``ring_model``, ``v``, ``N``, ``c0``, ``r_lo``, ``r_hi`` and
        ``asymmetric_branches`` (JSON: per branch its index, the symmetric branch and the
        branch point it leaves from, and why it ended).
    """
    from vesicle.filaments.ring import branches as ring_branches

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
            model=ring_model,
        )
    if str(branches.attrs.get("ring_model", ring_models.DEFAULT)) != ring_model:
        raise ParameterError(
            "branches", branches.attrs.get("ring_model"), f"must be a {ring_model} branch file"
        )
    rows, info = asymmetric_rows(
        branches, init, max_points=max_points, max_wall=max_wall, gauge=gauge
    )
    keep = ("v", "N", "tol", "c0", "gauge", "r_lo", "r_hi", "r_min_geom", "r_max_geom")
    attrs = provenance(
        family="ring",
        ring_model=ring_model,
        **{key: branches.attrs[key] for key in keep if key in branches.attrs},
        **branch_attrs(info),
        wall_time_total=time.perf_counter() - t_start,
    )
    return branch_file.rows_to_dataset(rows, "r", int(branches.attrs["N"]), attrs)


def branch_attrs(info: list[dict]) -> dict:
    """The attributes that describe the asymmetric branches of a branch file: the method
    and, as JSON, the description of each (:func:`asymmetric_rows`)."""
    return {
        "asymmetric_method": (
            "switch_branch at the antisymmetric branch points (the antisymmetric null "
            "vector), pseudo-arclength in r on all states"
        ),
        "asymmetric_switch_amplitude": SWITCH_AMPLITUDE,
        "asymmetric_branches": json.dumps(info),
    }


def asymmetric_points(ds: xr.Dataset, init: str | None = None) -> list[dict]:
    """The special points of the asymmetric branches of a ring branch file (source
    :data:`SOURCE`; those leaving the symmetric branch ``init``, or all), per branch
    (JSON-ready): its branch point (r, segment of the symmetric branch), the range of r it
    covers, why it ended, and its folds, stability changes (zeros of the largest growth
    rate, with the side of r where the branch is unstable) and force zeros."""
    out = []
    for desc in json.loads(str(ds.attrs.get("asymmetric_branches", "[]"))):
        if init is not None and desc["from"] != init:
            continue
        k = int(desc["index"])
        mine = branch_file.select(ds, SOURCE)
        if mine.size:  # (a branch that failed to start has no states)
            mine = mine[ds["asymmetric_branch"].values[mine] == k]
        kinds = ds["kind"].values[mine].astype(str)
        steps = mine[kinds == "step"]
        r = ds["r"].values[steps]
        folds = ds["r"].values[mine[kinds == "fold"]]
        specials = []
        for j in mine[np.isin(kinds, ("fold", "zero"))]:
            row = {
                "kind": str(ds["kind"].values[j]),
                "name": str(ds["name"].values[j]) or None,
                "status": str(ds["locate_status"].values[j]),
                "r": _num(ds["r"].values[j]),
                "energy": _num(ds["energy"].values[j]),
                "force": _num(ds["force"].values[j]),
                "growth_rate": _num(ds["growth_rate"].values[j]),
            }
            if row["kind"] == "zero" and row["name"] == "growth":
                r0 = float(ds["r"].values[j])
                at_fold = bool(np.any(np.abs(folds - r0) < AT_FOLD))
                row["unstable"] = "at the fold" if at_fold else _unstable_side(ds, steps, r0)
            specials.append(row)
        out.append(
            {
                "from": desc["from"],
                "branch_point_r": _num(desc["branch_point_r"]),
                "branch_point_segment": int(desc["branch_point_segment"]),
                "r_range": [_num(r.min()), _num(r.max())] if r.size else None,
                "points": int(steps.size),
                "end_status": str(desc["end_status"]),
                "end_reason": str(desc["end_reason"]),
                "special_points": specials,
            }
        )
    return out


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _unstable_side(ds: xr.Dataset, steps: np.ndarray, r0: float) -> str | None:
    """On which side of r0 the largest growth rate of a branch is positive, from its
    stored steps (in the order of their arclength) next to the zero (None if they do not
    say)."""
    r = ds["r"].values[steps]
    g = ds["growth_rate"].values[steps]
    i = int(np.argmin(np.abs(r - r0)))
    for a, b in ((i - 1, i), (i, i + 1)):
        if a >= 0 and b < steps.size and (r[a] - r0) * (r[b] - r0) < 0:
            if not (math.isfinite(g[a]) and math.isfinite(g[b])):
                return None
            return "above" if (g[b] - g[a]) * (r[b] - r[a]) > 0 else "below"
    return None


def lowest_state(ds: xr.Dataset, r: float) -> dict | None:
    """The lowest-energy state of the asymmetric branches of a ring branch file within
    1e-9 of ring radius ``r`` (a state the run solved exactly there), or None."""
    mine = branch_file.select(ds, SOURCE)
    sel = mine[np.abs(ds["r"].values[mine] - r) < 1e-9]
    if sel.size == 0:
        return None
    i = int(sel[np.argmin(ds["energy"].values[sel])])
    return {name: float(ds[name].values[i]) for name in SCALARS}

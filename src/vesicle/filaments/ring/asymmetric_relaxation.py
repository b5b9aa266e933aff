"""Relaxation of a ring state off the mirror symmetry (Sec. 4; docs/ring.md,
"Asymmetric states"): from the prolate and the oblate at r (:func:`relax_ring`), each
kicked along its least stable antisymmetric mode
(:func:`vesicle.solvers.sectors.least_stable_mode`), the time-accurate dynamics for
:data:`RELAX_PERIODS` e-folding times of that mode, then the pseudo-transient solver to
the steady state, and, while that steady state is unstable by its second variation
(:func:`vesicle.solvers.second_variation.second_variation`; Newton's method finds saddles
too), the same again from it along its least stable mode, :data:`RELAX_AGAIN` times at
most; the lower of the two states reached.
"""

from __future__ import annotations

import math
import time

from vesicle.errors import ParameterError, check_range
from vesicle.filaments.ring.asymmetric_measures import measures
from vesicle.filaments.ring.relaxation import free_shape, relax_ring
from vesicle.filaments.ring.state_measures import BRANCHES
from vesicle.model.dynamics import Problem
from vesicle.model.geometry import Contour
from vesicle.model.units import FORCE_UNIT
from vesicle.solvers.integrators import Result, fast
from vesicle.solvers.second_variation import second_variation
from vesicle.solvers.sectors import least_stable_mode

__all__ = ["RELAX_AGAIN", "RELAX_KICK", "RELAX_PERIODS", "relax_asymmetric"]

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
    for init in BRANCHES:
        left = max(max_wall - (time.perf_counter() - t0), 1.0)
        sym = relax_ring(problem, init=init, n=n, tol=tol, max_wall=left)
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
        res = free_shape(problem.v, "prolate", n, gauge=problem.gauge)
        res.problem = problem
        res.status = "not_converged"
        res.message = "no start relaxed to a converged state"
        return res, starts
    res, init = best
    res.message = f"reached from the {init}"
    res.wall_time = time.perf_counter() - t0
    return res, starts

r"""The ring's continuation system (Sec. 4): the steady ring problem at reduced volume v
as a :class:`vesicle.numerics.continuation.System` in λ = r, on mirror-symmetric states.

The unknowns are those of :class:`vesicle.solvers.integrators.FastSystem` at inv_dt = 0
(nodes, σ, p, the ring force F, the multiplier of the ring row :math:`\rho_{N/2} - r`),
restricted to the mirror-symmetric sector (:class:`vesicle.filaments.system.FilamentSystem`).
The arclength is :math:`\sqrt{\Delta r^2 + \overline{|\Delta\vec r_i|^2}}` (weight 1/√N
on the node coordinates, 0 on the multipliers), in steps of at most :data:`STEP_MAX`; a
refused step is halved down to :data:`STEP_MIN`; every fold and test-function zero
(:data:`TESTS`) is located to :data:`LOCATE_TOL` in r (docs/ring.md, "What is
computed").  :func:`branch_force_energy` gives f = 2 dE/dr of one state from the branch
tangent there.
"""

from __future__ import annotations

import functools
import math

from vesicle.filaments.ring.state_measures import pole_curvature
from vesicle.filaments.system import FilamentSystem
from vesicle.model import ring_models
from vesicle.model.dynamics import Problem
from vesicle.model.gauge import Gauge
from vesicle.model.geometry import Geometry
from vesicle.model.units import FORCE_UNIT
from vesicle.numerics.continuation import Point, Settings
from vesicle.solvers.integrators import Result

__all__ = [
    "JUMP_TOL",
    "LOCATE_TOL",
    "MAX_POINTS",
    "STEP_MAX",
    "STEP_MIN",
    "TANGENT_DELTA",
    "TESTS",
    "branch_force_energy",
]

#: largest step of the continuation, in its arclength sqrt(dr² + mean node displacement²)
#: (0.02 and 0.05 locate r_c, the folds and the force zero at v = 0.7, N = 120 to the
#: same 1e-8; 0.05 takes half the time)
STEP_MAX = 0.05

#: smallest step of the continuation before a branch is declared ended (a refused step
#: is halved)
STEP_MIN = 1e-6

#: largest distance (R0) a node may land from its predicted position in one step
JUMP_TOL = 0.05

#: bound on the error in r of every located point (fold, test-function zero, grid radius)
LOCATE_TOL = 1e-8

#: continuation points per side of a branch, at most
MAX_POINTS = 1500

#: corrector iterations before a step is refused
_MAX_NEWTON = 8

#: the names of the test functions of a full branch: the largest growth rate of each
#: mirror sector, and the ring force
TESTS = ("growth_symmetric", "growth_antisymmetric", "force")


class _RingSystem(FilamentSystem):
    r"""The steady ring problem at reduced volume v and N intervals as a
    :class:`vesicle.numerics.continuation.System` in λ = r, on mirror-symmetric states
    (:class:`vesicle.filaments.system.FilamentSystem`; the ring row is ρ_{N/2} − r), at
    spontaneous curvature ``c0``."""

    def __init__(
        self,
        v: float,
        n: int,
        tol: float,
        gauge: Gauge,
        c0: float = 0.0,
        *,
        ring_model: str = ring_models.DEFAULT,
        sector: str = "symmetric",
    ):
        self.v = float(v)
        self.ring_model = ring_models.check_model(ring_model)
        problem = Problem(
            mode="area_volume",
            v=self.v,
            ring=1.0,
            gauge=gauge,
            c0=c0,
            ring_model=self.ring_model,
        )
        super().__init__(
            problem,
            n,
            tol,
            param="ring",
            load="ring_force",
            sector=sector,
            jump_tol=JUMP_TOL,
        )

    def tests(self) -> dict:
        """The test functions of :data:`TESTS` (their zeros: stability changes, the
        force-free states)."""

        def force(p: Point) -> float:
            return float(self.unpack(p.x)[2]["ring_force"]) / FORCE_UNIT

        return {
            "growth_symmetric": self.rate_test("growth_rate_symmetric"),
            "growth_antisymmetric": self.rate_test("growth_rate_antisymmetric"),
            "force": force,
        }

    def scalars(self, geo: Geometry, lam: dict) -> dict[str, float]:
        """The ring force and the pole curvature of a continuation point."""
        return {
            "force": float(lam["ring_force"]) / FORCE_UNIT,
            "pole_curvature": pole_curvature(geo),
        }

    def settings(self, **kw) -> Settings:
        """The continuation settings of the ring (module docstring), updated by ``kw``."""
        return self.stepped_settings(STEP_MAX, STEP_MIN, LOCATE_TOL, MAX_POINTS, _MAX_NEWTON, **kw)


#: half-width (in r) of the central difference of E along the branch tangent for the
#: 2 dE/dr of one state (:func:`branch_force_energy`)
TANGENT_DELTA = 1e-4


def branch_force_energy(result: Result) -> float:
    """f = 2 dE/dr (docs/ring.md, "Three forces") along the branch through one converged,
    mirror-symmetric ring state: the branch tangent of the steady system at the state
    (:meth:`vesicle.filaments.system.FilamentSystem.branch_derivative`, one solve with its Jacobian)
    and the central difference of E (Eq. 1, at the state's c0) over ± :data:`TANGENT_DELTA`
    along it, without solving the neighbouring states.  NaN for a state that did not
    converge or has no ring."""
    problem = result.problem
    if problem.ring is None or not result.converged or problem.v is None:
        return math.nan
    sysr = _system_for(float(problem.v), result.contour.n, result.tol, problem.gauge, problem.c0)
    x = sysr.x_of(result)
    c0 = problem.c0
    return 2.0 * sysr.branch_derivative(
        x, float(problem.ring), lambda geo: geo.energy(c0), h=TANGENT_DELTA
    )


@functools.lru_cache(maxsize=8)
def _system_for(v: float, n: int, tol: float, gauge: Gauge, c0: float = 0.0) -> _RingSystem:
    """A continuation system of one (v, N, tol, gauge, c0), built once
    (:func:`branch_force_energy`)."""
    return _RingSystem(v, n, tol, gauge, c0)

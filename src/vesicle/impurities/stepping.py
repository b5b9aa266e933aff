r"""The time stepper of the impurity dynamics: explicit and linearly implicit steps of
Eqs. 19 and 22 (Sec. 5) from frame to frame.

``"implicit"``: linearly implicit Euler steps of the coupled system
(:mod:`vesicle.impurities.implicit_system`), fixed (``dt`` given; optionally with the LU of
the first step, ``frozen``) or adaptive (one step of Δt against two of Δt/2, the
extrapolated result kept, the error held below rtol times the amplitudes of φ and of the
shape deviation plus atol).  ``"explicit"``: the paper's forward Euler of Eqs. 10, 11 and
22 with the multipliers of Eq. 6.  After every step the area is projected back to 4π
(:func:`project_constraints`) and ∫φ dA of Eq. 20 is restored
(:func:`vesicle.impurities.equations.conserve`).  The method is in docs/impurities.md.
"""

from __future__ import annotations

import math
import time

import numpy as np

from vesicle.impurities.diagnostics import shape_amplitude
from vesicle.impurities.equations import conserve, constrained_velocity, normal_velocity, phi_rate
from vesicle.impurities.implicit_system import _ImplicitSystem, _Layout, _linearise
from vesicle.impurities.parameters import ImpurityParams
from vesicle.model.gauge import EQUAL, Gauge
from vesicle.model.geometry import Contour, Geometry
from vesicle.model.operators import cumulative_integral
from vesicle.model.units import AREA_SPHERE

__all__ = [
    "JACOBIAN_REUSE",
    "Progress",
    "explicit_dt",
    "explicit_steps",
    "implicit_steps",
    "project_constraints",
    "start_state",
]

#: adaptive steps reuse the stiffness built at an earlier point while no local unknown
#: (ρ, z in R0, φ in R0⁻², W) has moved by more than this since (docs/impurities.md)
JACOBIAN_REUSE = 1e-2


def project_constraints(rho: np.ndarray, z: np.ndarray, area: float = AREA_SPHERE):
    """Move the nodes along the exact gradient of the discrete area until A = ``area``
    (at most two Newton iterations, quadratic convergence; none once A is within four
    rounding units of the target), then shift z so that (z_0 + z_N)/2 = 0: the
    projection onto the constraints after a linearised step."""
    rho = rho.copy()
    z = z.copy()
    for _ in range(2):
        geo = Geometry(rho, z)
        gap = area - geo.area
        if abs(gap) <= 4.0 * np.finfo(float).eps * area:
            break
        gr, gz = geo.area_gradient()
        gr[0] = gr[-1] = 0.0
        c = gap / float(gr @ gr + gz @ gz)
        rho = rho + c * gr
        z = z + c * gz
    z = z - 0.5 * (z[0] + z[-1])
    return rho, z


def _bad_state(rho: np.ndarray, z: np.ndarray, phi: np.ndarray, gauge: Gauge = EQUAL) -> str:
    """Why a state is unusable, or ''."""
    if not (np.all(np.isfinite(rho)) and np.all(np.isfinite(z)) and np.all(np.isfinite(phi))):
        return "non-finite state"
    if gauge.collapsed(rho, z):
        return "nodes colliding"
    if np.any(rho[1:-1] <= 0.0):
        return "contour crossed the axis"
    return ""


def _explicit_step_fields(geo: Geometry, phi: np.ndarray, params: ImpurityParams, dt: float):
    """(ρ̇, ż, φ̇, σ, drift) of the paper's explicit scheme at one state."""
    # weak pull toward equal chords (as in vesicle.solvers.integrators.explicit)
    s = geo.arclength
    pull = (0.01 / dt) * (s[-1] * np.arange(geo.n + 1) / geo.n - s)
    pull[0] = pull[-1] = 0.0
    t_r, t_z = geo.tangent
    vn, sigma, drift = constrained_velocity(
        geo, phi, params, gamma=0.02 / dt, gauge=(pull * t_r, pull * t_z)
    )
    q = cumulative_integral(vn * geo.c2 * geo.g)
    vt = -q + (s / s[-1]) * q[-1] + pull  # Eq. 10 plus the pull
    vt[0] = vt[-1] = 0.0
    n_r, n_z = geo.normal
    rdot = vn * n_r + vt * t_r
    zdot = vn * n_z + vt * t_z
    rdot[0] = rdot[-1] = 0.0
    return rdot, zdot, phi_rate(geo, phi, vn, vt, params), sigma, drift


def explicit_dt(n: int, params: ImpurityParams) -> float:
    """Forward-Euler step of the explicit scheme: 0.03 Δs⁴ min(1, 1/(d b)), Δs = π/N."""
    ds = math.pi / n
    return 0.03 * ds**4 * min(1.0, 1.0 / (params.d * params.b))


def _error_norm(
    lay: _Layout,
    y1: np.ndarray,
    y2: np.ndarray,
    y0: np.ndarray,
    rtol,
    atol,
    geo: Geometry | None = None,
):
    """max over φ and the shape of |y2 − y1| / (rtol · amplitude + atol), gauge-invariant:
    the shape by the normal component of the node difference, φ after removing the change
    that a tangential shift of the nodes alone makes (∂_sφ t·δr), both in the frame of the
    step's start (node motion along the curve is the gauge's, not the dynamics'); ``geo``
    is the geometry of y0 if at hand."""
    r1, z1, p1, *_ = lay.unpack(y1)
    r2, z2, p2, *_ = lay.unpack(y2)
    r0, z0, p0, *_ = lay.unpack(y0)
    if geo is None:
        geo = Geometry(r0, z0)
    (n_r, n_z), (t_r, t_z) = geo.normal, geo.tangent
    d_r, d_z = r2 - r1, z2 - z1
    amp_phi = float(np.max(np.abs(p0)))
    amp_r = shape_amplitude(r0, z0)
    slide = geo.ds(p0, +1) * (t_r * d_r + t_z * d_z)
    e_phi = float(np.max(np.abs(p2 - p1 - slide))) / (rtol * amp_phi + atol)
    e_r = float(np.max(np.abs(n_r * d_r + n_z * d_z))) / (rtol * amp_r + atol)
    return max(e_phi, e_r)


# ----------------------------------------------------------------------------- runs


def start_state(contour: Contour, phi: np.ndarray, method: str, gauge: Gauge):
    """(ρ, z, φ) of the start: copies of the input, the nodes first placed by an adaptive
    gauge for the implicit scheme (φ interpolated along the meridian), φ shifted to
    ∫φ dA = 0 (Eq. 20)."""
    rho = contour.rho.copy()
    z = contour.z.copy()
    phi = np.asarray(phi, dtype=float).copy()
    if method == "implicit" and gauge.adaptive:
        rho, z, phi = gauge.place(rho, z, fields=(phi,))
    phi, _ = conserve(Geometry(rho, z), phi)
    return rho, z, phi


class Progress:
    """A run between two steps: the time ``t``, the present state (ρ, z, φ, σ), the next
    frame ``k_next`` of ``times``, the frames recorded so far, the step statistics and the
    status with its message; ``max_steps`` and ``max_wall`` (seconds since ``t_wall``) are
    the budgets."""

    def __init__(self, times, rho, z, phi, sigma, *, max_steps, max_wall, t_wall):
        self.times = times
        self.rho, self.z, self.phi, self.sigma = rho, z, phi, sigma
        self.t = 0.0
        self.k_next = 0
        self.frames: dict[str, list] = {"t": [], "rho": [], "z": [], "phi": [], "sigma": []}
        self.stats = {
            "steps": 0,
            "rejected": 0,
            "dt_min": math.inf,
            "dt_max": 0.0,
            "max_phi_shift": 0.0,
        }
        self.status, self.message = "completed", ""
        self.max_steps, self.max_wall, self.t_wall = max_steps, max_wall, t_wall

    @property
    def running(self) -> bool:
        """Frames are still to be reached."""
        return self.k_next < len(self.times)

    def record(self) -> None:
        """Store the present state as the frame ``k_next`` and go on to the next one."""
        self.frames["t"].append(self.t)
        self.frames["rho"].append(self.rho.copy())
        self.frames["z"].append(self.z.copy())
        self.frames["phi"].append(self.phi.copy())
        self.frames["sigma"].append(float(self.sigma))
        self.k_next += 1

    def record_due(self) -> None:
        """Record every frame at or before the present time (the start's)."""
        while self.running and self.times[self.k_next] <= self.t + 1e-14:
            self.record()

    def count_step(self, h: float) -> None:
        """Count an accepted step of size ``h``."""
        self.stats["steps"] += 1
        self.stats["dt_min"] = min(self.stats["dt_min"], h)
        self.stats["dt_max"] = max(self.stats["dt_max"], h)

    def stop(self, status: str, message: str) -> None:
        self.status, self.message = status, message

    def out_of_budget(self) -> bool:
        """Whether a budget is spent (the run then stops with status ``"stopped"``)."""
        if (
            self.stats["steps"] >= self.max_steps
            or time.perf_counter() - self.t_wall > self.max_wall
        ):
            self.stop("stopped", "step or wall-time budget reached")
            return True
        return False

    def finish(self) -> dict[str, np.ndarray]:
        """Close the statistics (wall time; dt_min 0 without a step) and return the frames
        as arrays ``times``, ``rho``, ``z``, ``phi``, ``sigma``."""
        self.stats["wall_time"] = time.perf_counter() - self.t_wall
        if not math.isfinite(self.stats["dt_min"]):
            self.stats["dt_min"] = 0.0
        out = {k: np.asarray(v) for k, v in self.frames.items()}
        out["times"] = out.pop("t")
        return out


def explicit_steps(prog: Progress, params: ImpurityParams, n: int, dt: float | None) -> None:
    """Advance ``prog`` to its last frame with the paper's explicit scheme (steps of ``dt``,
    default :func:`explicit_dt`, cut to hit the frames)."""
    step_dt = dt if dt is not None else explicit_dt(n, params)
    stats = prog.stats
    geo = Geometry(prog.rho, prog.z)
    while prog.running:
        h = min(step_dt, prog.times[prog.k_next] - prog.t)
        rdot, zdot, phidot, prog.sigma, _ = _explicit_step_fields(geo, prog.phi, params, step_dt)
        prog.rho = prog.rho + h * rdot
        prog.z = prog.z + h * zdot
        phi = prog.phi + h * phidot
        geo = Geometry(prog.rho, prog.z)
        prog.phi, shift = conserve(geo, phi)
        stats["max_phi_shift"] = max(
            stats["max_phi_shift"], abs(shift) / max(np.abs(prog.phi).max(), 1e-300)
        )
        prog.t += h
        prog.count_step(h)
        if prog.t >= prog.times[prog.k_next] - 1e-12 * step_dt:
            prog.t = float(prog.times[prog.k_next])
            prog.record()
            bad = _bad_state(prog.rho, prog.z, prog.phi)
            if bad:
                prog.stop("diverged", bad)
                break
        if prog.out_of_budget():
            break


def initial_multipliers(geo: Geometry, phi: np.ndarray, params: ImpurityParams) -> np.ndarray:
    """(σ, drift) of least squares for v_n of Eq. 19 at the start: the multipliers of the
    first linearisation."""
    v0 = normal_velocity(geo, phi, params)
    a = np.stack([-geo.h, geo.normal[1]], axis=1)
    w = np.sqrt(np.maximum(geo.ops.w * geo.rho * geo.g, 1e-12))
    lam0, *_ = np.linalg.lstsq(a * w[:, None], -v0 * w, rcond=None)
    return lam0


class _ImplicitStepper:
    """The linearly implicit steps of one run: the unknowns ``y`` of the present state
    (with ``geo_y``, its geometry), and what goes on from step to step: the LU of the
    first step (``frozen``), the linearisation ``lin`` at the start of an adaptive step
    with ``y_k``, the state whose stiffness it carries, the one at the last midpoint
    (``lin_m``, ``y_km``), and whether a rejected step is retried with a new stiffness."""

    def __init__(self, params, n, gauge, prog: Progress, *, dt, frozen, reuse, rtol, atol):
        self.sysm = _ImplicitSystem(params, n, gauge)
        self.lay = self.sysm.lay
        self.dt, self.frozen, self.reuse, self.rtol, self.atol = dt, frozen, reuse, rtol, atol
        self.y = self.lay.pack(prog.rho, prog.z, prog.phi, prog.sigma, 0.0)
        geo = Geometry(prog.rho, prog.z)
        self.y[self.lay.off_lam :] = initial_multipliers(geo, prog.phi, params)
        self.geo_y = geo
        self.frozen_lu = None
        self.lin = None
        self.y_k = None
        self.lin_m = self.y_km = None
        self.retry = False

    def attempt(self, step: float, stats: dict) -> tuple[np.ndarray | None, float, str]:
        """(the new unknowns, the error norm, why the new state is unusable or '') of one
        step of size ``step`` from ``y``."""
        try:
            if self.dt is not None:
                y_new, err = self._fixed(step, stats), 0.0
            else:
                y_new, err = self._adaptive(step, stats)
        except (RuntimeError, ValueError) as exc:  # singular matrix
            return None, math.inf, f"linear solve failed: {exc}"
        failure = "" if y_new is None else _bad_state(*self.lay.unpack(y_new)[:3], self.lay.gauge)
        return y_new, err, failure

    def _fixed(self, step: float, stats: dict) -> np.ndarray:
        """A plain linearly implicit Euler step (with the first step's LU if ``frozen``)."""
        sysm, y, dt = self.sysm, self.y, self.dt
        if self.frozen and abs(step - dt) <= 1e-9 * dt:
            if self.frozen_lu is None:
                self.lin = sysm.linearisation(y, self.geo_y)
                stats["jacobians"] += 1
                self.frozen_lu, res = sysm.factor(self.lin, dt), self.lin.res
            else:
                res = sysm.residual(y, self.geo_y)[0]
            return y + self.frozen_lu.solve(-res)
        y_new = y + sysm.solve(sysm.linearisation(y, self.geo_y), step)
        stats["jacobians"] += 1
        return y_new

    def _adaptive(self, step: float, stats: dict) -> tuple[np.ndarray, float]:
        """An extrapolated step and its error norm; a rejected step keeps its start, and
        its stiffness unless retried."""
        y = self.y
        if self.lin is None or self.lin.y is not y or (self.retry and self.y_k is not y):
            self.lin, self.y_k = _linearise(
                self.sysm, None if self.retry else self.lin, y, self.y_k, self.reuse, self.geo_y
            )
            stats["jacobians"] += self.y_k is y
        self.retry = False
        y_new, y1, y2, self.lin_m, self.y_km = self.sysm.extrapolated_step(
            self.lin, step, self.y_k, self.reuse
        )
        stats["jacobians"] += self.y_km is self.lin_m.y
        return y_new, _error_norm(self.lay, y1, y2, y, self.rtol, self.atol, self.lin.geo)

    def accept(self, y_new: np.ndarray, prog: Progress) -> None:
        """Take ``y_new``: projected onto the constraints, φ conserved (its shift counted),
        the latest stiffness kept for the next step; the state of ``prog`` updated."""
        rho_n, z_n, phi_n, s_n, d_n, _ = self.lay.unpack(y_new)
        rho_n, z_n = project_constraints(rho_n, z_n)
        geo = Geometry(rho_n, z_n)
        phi_n, shift = conserve(geo, phi_n)
        amp = max(float(np.max(np.abs(phi_n))), 1e-300)
        prog.stats["max_phi_shift"] = max(prog.stats["max_phi_shift"], abs(shift) / amp)
        self.y = self.lay.pack(rho_n, z_n, phi_n, s_n, d_n)
        self.geo_y = geo
        if self.dt is None:  # the latest stiffness goes on to the next step
            self.lin, self.y_k = self.lin_m, self.y_km
        prog.rho, prog.z, prog.phi, prog.sigma = rho_n, z_n, phi_n, float(s_n)


def implicit_steps(
    prog: Progress,
    params: ImpurityParams,
    n: int,
    gauge: Gauge,
    *,
    dt: float | None,
    dt0: float,
    dt_max: float,
    rtol: float,
    atol: float,
    frozen: bool,
    reuse: float,
) -> None:
    """Advance ``prog`` to its last frame with linearly implicit steps: of size ``dt``, or
    adaptive from ``dt0`` up to ``dt_max`` (arguments of
    :func:`vesicle.impurities.run.simulate`)."""
    st = _ImplicitStepper(
        params, n, gauge, prog, dt=dt, frozen=frozen, reuse=reuse, rtol=rtol, atol=atol
    )
    h = dt if dt is not None else dt0
    prog.stats["jacobians"] = 0
    while prog.running:
        if prog.out_of_budget():
            break
        target = prog.times[prog.k_next]
        step = min(h, target - prog.t)
        hit = step >= target - prog.t - 1e-14 * max(1.0, target)
        y_new, err, failure = st.attempt(step, prog.stats)
        bad = failure or ("step error not finite" if not math.isfinite(err) else "")
        if bad or err > 1.0:
            prog.stats["rejected"] += 1
            if dt is None and st.y_k is not st.y:  # retried with the stiffness of its start
                st.retry = True
                continue
            if dt is not None or step < 1e-14:
                prog.stop("diverged", bad or "step error above tolerance")
                break
            h = step * (0.2 if bad else max(0.2, 0.9 / err**0.5))
            continue
        st.accept(y_new, prog)
        prog.t = float(target) if hit else prog.t + step
        prog.count_step(step)
        if hit:
            prog.record()
        if dt is None:
            grow = 3.0 if err == 0.0 else min(3.0, max(0.2, 0.9 / err**0.5))
            # a step cut short to hit a frame does not limit the next one
            h = min(dt_max, max(h, step) * grow if not hit else max(h, step * grow))

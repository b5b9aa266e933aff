"""A run of the impurity dynamics (Sec. 5, Eqs. 19 and 22): :func:`simulate` and its
result :class:`ImpurityRun`.

:func:`simulate` integrates Eqs. 19 and 22 from a contour and a field φ and records the
state at given times (:mod:`vesicle.impurities.stepping`); :class:`ImpurityRun` holds the
frames, their diagnostics (spectra, dominant modes, domain counts, area, volume, ∫φ dA of
Eq. 20, F of Eqs. 1 and 16-18), the early and late stage compared with l* of Eq. 25, and
its Dataset (:mod:`vesicle.impurities.run_dataset`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vesicle.errors import ParameterError, check_range
from vesicle.impurities.diagnostics import (
    L_MAX_SPECTRUM,
    arclength_spectrum,
    domain_count,
    dominant_mode,
    shape_amplitude,
)
from vesicle.impurities.equations import free_energy
from vesicle.impurities.linear_theory import most_unstable_mode
from vesicle.impurities.parameters import ImpurityParams
from vesicle.impurities.run_dataset import run_dataset
from vesicle.impurities.spectra import field_spectrum, shape_spectrum
from vesicle.impurities.stepping import (
    JACOBIAN_REUSE,
    Progress,
    explicit_steps,
    implicit_steps,
    start_state,
)
from vesicle.model.gauge import DEFAULT as DEFAULT_GAUGE
from vesicle.model.gauge import Gauge
from vesicle.model.geometry import Contour, Geometry
from vesicle.model.shapes import check_n
from vesicle.model.units import AREA_SPHERE, reduced_volume

__all__ = ["METHODS", "ImpurityRun", "simulate"]

#: integrator names accepted by :func:`simulate`
METHODS = ("implicit", "explicit")


@dataclass
class ImpurityRun:
    """A simulation of Eqs. 19 and 22 recorded at ``times``.

    Attributes
    ----------
    params, n, method, seed : what was run (``seed`` None for a non-random start).
    times : (T,) frame times; rho, z, phi : (T, N+1) node values; sigma : (T,) tension.
    status : ``"completed"``, ``"diverged"`` (a step failed even at the smallest Δt: the
        frames stop there) or ``"stopped"`` (step or wall-time budget).
    stats : steps, rejected steps, smallest and largest Δt, wall time, largest conservation
        shift relative to max|φ|.
    init : the start (``noise`` amplitudes ζ_l, l_noise, amplitude) for the provenance.
    """

    params: ImpurityParams
    n: int
    method: str
    times: np.ndarray
    rho: np.ndarray
    z: np.ndarray
    phi: np.ndarray
    sigma: np.ndarray
    status: str = "completed"
    message: str = ""
    seed: int | None = None
    t_end: float = 0.0
    stats: dict[str, Any] = field(default_factory=dict)
    init: dict[str, Any] = field(default_factory=dict)
    l_max: int = L_MAX_SPECTRUM
    _diag: dict[str, np.ndarray] | None = field(default=None, repr=False)

    # ---------------------------------------------------------------- diagnostics
    @property
    def diagnostics(self) -> dict[str, np.ndarray]:
        """Per-frame spectra, modes, domain counts, area, volume, ∫φ dA, the bending energy
        (``energy``), F (``free_energy``, Eqs. 1 and 16-18) and each node's s/L."""
        if self._diag is None:
            keys = (
                "shape_spectrum",
                "phi_spectrum",
                "phi_spectrum_s",
                "dominant_mode",
                "shape_dominant_mode",
                "domain_count",
                "area",
                "volume",
                "phi_integral",
                "energy",
                "free_energy",
                "arclength_fraction",
                "phi_max",
                "shape_amplitude",
            )
            out: dict[str, list] = {k: [] for k in keys}
            for rho, z, phi in zip(self.rho, self.z, self.phi):
                geo = Geometry(rho, z)
                ps = field_spectrum(rho, z, phi, self.l_max)
                ss = shape_spectrum(rho, z, self.l_max)
                pa = arclength_spectrum(phi, self.l_max, Contour(rho, z))
                out["phi_spectrum"].append(ps)
                out["phi_spectrum_s"].append(pa)
                out["shape_spectrum"].append(ss)
                out["dominant_mode"].append(dominant_mode(pa, 1))
                out["shape_dominant_mode"].append(dominant_mode(ss, 2))
                out["domain_count"].append(domain_count(phi))
                out["area"].append(geo.area)
                out["volume"].append(geo.volume)
                out["phi_integral"].append(geo.integrate(phi))
                parts = free_energy(geo, phi, self.params)
                out["energy"].append(parts["bending"])
                out["free_energy"].append(parts["total"])
                out["arclength_fraction"].append(geo.arclength / geo.arclength[-1])
                out["phi_max"].append(float(np.max(np.abs(phi))))
                out["shape_amplitude"].append(shape_amplitude(rho, z))
            self._diag = {k: np.asarray(v) for k, v in out.items()}
        return self._diag

    def early_index(self, fraction: float = 0.5) -> int:
        """The early stage: the first frame where max|φ| reaches ``fraction`` of its largest
        value over the run (the end of the linear growth, the pattern just formed)."""
        amp = self.diagnostics["phi_max"]
        return int(np.argmax(amp >= fraction * np.max(amp)))

    def early_window(self) -> tuple[int, int, int]:
        """(i50, i90, i_dom): the frames where max|φ| first reaches 50 % and 90 % of its
        largest value, and the first frame of [i50, i90] with the largest domain count.

        The linear instability has formed its pattern by i50 and saturated by i90; domains
        only merge afterwards.  Near the poles a P_l mode is larger than near the equator, so
        at i50 the equatorial domains can still be below the 10 % threshold of
        :func:`domain_count`: the early domain count is the largest count in the window.
        """
        i50 = self.early_index(0.5)
        i90 = max(self.early_index(0.9), i50)
        dc = self.diagnostics["domain_count"][i50 : i90 + 1]
        return i50, i90, i50 + int(np.argmax(dc))

    def summary(self) -> dict[str, Any]:
        """A JSON-able digest: l* of Eq. 25, early and late dominant modes and domain counts
        (early: see :meth:`early_window`; the modes at i50, the domain count the largest in
        the window), conservation of ∫φ dA and of the area, t_end and the wall time."""
        dg = self.diagnostics
        ie, i90, idom = self.early_window()
        early_dc = int(dg["domain_count"][idom])
        # a pattern formed if max|φ| grew well above its start (else "early" is meaningless)
        formed = bool(np.max(dg["phi_max"]) > 2.0 * dg["phi_max"][0])
        lstar = most_unstable_mode(
            self.params.b,
            self.params.a2,
            self.params.lam,
            self.params.d,
            self.params.c0,
            self.params.p,
            l_min=2,
        )
        return {
            "params": self.params.as_dict(),
            "n": self.n,
            "method": self.method,
            "seed": self.seed,
            "status": self.status,
            "message": self.message,
            "l_star_linear": lstar.l,
            "beta_star_linear": lstar.beta_plus,
            "t_early": float(self.times[ie]),
            "t_saturated": float(self.times[i90]),
            "t_early_domains": float(self.times[idom]),
            "early_dominant_mode": int(dg["dominant_mode"][ie]),
            "late_dominant_mode": int(dg["dominant_mode"][-1]),
            "early_shape_dominant_mode": int(dg["shape_dominant_mode"][ie]),
            "late_shape_dominant_mode": int(dg["shape_dominant_mode"][-1]),
            "early_domain_count": early_dc,
            "late_domain_count": int(dg["domain_count"][-1]),
            "pattern_formed": formed,
            "coarsened": formed and bool(dg["domain_count"][-1] < early_dc),
            "max_domain_count": int(np.max(dg["domain_count"])),
            "max_abs_phi_integral": float(np.max(np.abs(dg["phi_integral"]))),
            "max_rel_area_error": float(np.max(np.abs(dg["area"] / AREA_SPHERE - 1.0))),
            "late_phi_max": float(dg["phi_max"][-1]),
            "late_reduced_volume": reduced_volume(float(dg["area"][-1]), float(dg["volume"][-1])),
            "t_end": float(self.times[-1]),
            "t_end_requested": float(self.t_end),
            "frames": len(self.times),
            **self.stats,
        }

    def to_dataset(self):
        """The run as an :class:`xarray.Dataset` with dimensions ``time``, ``s`` and ``l``
        (:func:`vesicle.impurities.run_dataset.run_dataset`)."""
        return run_dataset(self)


def simulate(
    params: ImpurityParams,
    contour: Contour,
    phi: np.ndarray,
    times: np.ndarray,
    *,
    method: str = "implicit",
    dt: float | None = None,
    dt0: float = 1e-6,
    dt_max: float = 1e-2,
    rtol: float = 1e-3,
    atol: float = 1e-7,
    max_steps: int = 1_000_000,
    max_wall: float = math.inf,
    seed: int | None = None,
    init: dict[str, Any] | None = None,
    gauge: Gauge = DEFAULT_GAUGE,
    frozen: bool = False,
    reuse: float = JACOBIAN_REUSE,
) -> ImpurityRun:
    r"""Integrate Eqs. 19 and 22 from (``contour``, ``phi``) and record the state at ``times``.

    Parameters
    ----------
    params : the parameters of Eq. 23 and the pressure.
    contour : the start (area 4π for the area constraint to be met from the outset).
    phi : φ at the nodes at t = 0 (shifted to ∫φ dA = 0 before the first step).
    times : increasing frame times, the first ≥ 0 (frames are hit exactly).
    method : ``"implicit"`` (linearly implicit, docs/impurities.md) or ``"explicit"``.
    dt : fixed step (implicit: plain linearly implicit Euler; explicit: default
        :func:`~vesicle.impurities.stepping.explicit_dt`).  ``None`` with ``"implicit"``:
        adaptive extrapolated steps.
    dt0, dt_max, rtol, atol : first step, largest step and the error tolerances of the
        adaptive scheme (error of a step ≤ rtol · amplitude + atol for φ and the shape).
    max_steps, max_wall : budgets; on exhaustion the run stops with status ``"stopped"``.
    seed, init : stored with the run for its provenance.
    gauge : the node placement of the implicit scheme (:mod:`vesicle.model.gauge`); an adaptive
        gauge first places the start's nodes (:meth:`vesicle.model.gauge.Gauge.place`, φ
        interpolated along the meridian), so that the first step carries no tangential
        redistribution (the explicit scheme keeps Eq. 10 and equal chords).
    frozen : with ``dt`` (implicit): every step of size ``dt`` solves with the LU of the
        first step's matrix M/Δt + K, the Jacobian frozen at the start (a residual and a
        back-substitution per step).  Still first order in time; about a steady state,
        e.g. the small perturbations of the sphere in
        :func:`~vesicle.impurities.measured_rates.linear_mode_rate`, it changes
        the linearised dynamics only by the drift of the Jacobian, of the order of the
        perturbation.
    reuse : adaptive steps (``dt`` None): the stiffness K built at an earlier point is
        used again while no local unknown (ρ, z, φ, W) has moved by more than ``reuse``
        since (0: a new K at the start and at the midpoint of every step); a step
        rejected with an older K at its start is retried with a new one at the same Δt
        (docs/impurities.md).

    Returns
    -------
    ImpurityRun
    """
    times, n = _checked_inputs(method, times, dt, contour)
    t_wall = time.perf_counter()
    rho, z, phi = start_state(contour, phi, method, gauge)
    sigma = -0.5 * params.p  # the sphere's tension; refined by the first step
    prog = Progress(
        times, rho, z, phi, sigma, max_steps=max_steps, max_wall=max_wall, t_wall=t_wall
    )
    prog.record_due()
    if method == "explicit":
        explicit_steps(prog, params, n, dt)
    else:
        implicit_steps(
            prog,
            params,
            n,
            gauge,
            dt=dt,
            dt0=dt0,
            dt_max=dt_max,
            rtol=rtol,
            atol=atol,
            frozen=frozen,
            reuse=reuse,
        )
    frames = prog.finish()
    return ImpurityRun(
        params=params,
        n=n,
        method=method,
        **frames,
        status=prog.status,
        message=prog.message,
        seed=seed,
        t_end=float(times[-1]),
        stats=prog.stats,
        init=dict(init or {}),
        l_max=min(L_MAX_SPECTRUM, n // 2),
    )


def _checked_inputs(method: str, times: Any, dt: float | None, contour: Contour):
    """(the frame times as an array, N) after checking ``method``, ``times`` and ``dt``."""
    if method not in METHODS:
        raise ParameterError("method", method, f"must be one of {', '.join(METHODS)}")
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or len(times) < 1 or times[0] < 0 or np.any(np.diff(times) <= 0):
        raise ParameterError("times", times, "must be increasing times >= 0")
    if dt is not None:
        check_range("dt", dt, 0.0, None, lo_open=True)
    n = check_n(contour.n)
    return times, n

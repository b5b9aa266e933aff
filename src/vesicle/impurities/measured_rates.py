r"""The growth rates of Eq. 26 measured in the simulation of Eqs. 19 and 22 (Sec. 5).

:func:`linear_mode_rate` starts on the β+ eigenvector of one mode l of Eq. 26 about the
unit sphere, subtracts an unperturbed run, and fits the growth of the projection on the
left eigenvector: the check of the discretisation against the linear theory
(:mod:`vesicle.impurities.linear_theory`, Eqs. 24-26; table in docs/impurities.md).
"""

from __future__ import annotations

import math

import numpy as np

from vesicle.errors import check_int
from vesicle.impurities.linear_theory import matrix
from vesicle.impurities.parameters import ImpurityParams
from vesicle.impurities.run import simulate
from vesicle.impurities.spectra import field_spectrum, shape_spectrum
from vesicle.impurities.starts import legendre_field, unit_sphere
from vesicle.model.shapes import check_n, legendre

__all__ = ["linear_mode_rate"]


def linear_mode_rate(
    params: ImpurityParams,
    l: int,
    n: int = 32,
    *,
    amplitude: float = 1e-4,
    steps: int = 150,
    dt_beta: float = 0.005,
    fit_from: float = 1.0 / 3.0,
    frozen: bool = True,
) -> dict[str, float]:
    r"""Growth rate of the β+ mode l of Eq. 26, measured in the simulation.

    The run starts on the eigenvector (δ+, ζ+) of Eq. 26 (r = 1 + δ+P_l, φ = ζ+P_l, the
    larger component = ``amplitude``) and takes ``steps`` fixed steps
    Δt = dt_beta/max(|β+|, 1).
    An unperturbed run (the discrete sphere, φ = 0) is subtracted mode by mode, since the
    discrete sphere is steady only to O(Δs⁴); the difference (δ_l, ζ_l) is projected on the
    left eigenvector of β+ and log|a+(t)| fitted over the steps after ``fit_from``·steps.
    With ``frozen`` both runs solve every step with the LU of their first step
    (:func:`simulate`): a perturbation of 1e-4 changes the Jacobian by that order; with
    the Fig. 4 parameters (N = 32, l = 2-6) the measured rates stay within 3e-6 of
    max(|β+|, 1) of those with a new Jacobian every step, at a quarter of the cost.

    Returns
    -------
    dict with ``beta_plus`` (Eq. 26), ``measured`` (the fitted slope), ``measured_corrected``
    (the step's own bias removed: a linear mode is multiplied by 1/(1 − βΔt) per linearly
    implicit Euler step, so β = (1 − e^{−sΔt})/Δt for the fitted slope s), the relative
    errors of both (relative to max(|β+|, 1)), ``dt``, ``n``, ``l``.
    """
    l = check_int("l", l, 2, 200)
    n = check_n(n)
    m = matrix(l, params.b, params.a2, params.lam, params.d, params.c0, params.p)
    w, v = np.linalg.eig(m)
    vp = v[:, np.argmax(w.real)].real
    vp = vp / np.max(np.abs(vp))
    wl, u = np.linalg.eig(m.T)
    up = u[:, np.argmax(wl.real)].real
    beta = float(np.max(w.real))
    scale = max(abs(beta), 1.0)  # a neutral mode (β+ = 0) is timed in units of 1
    dt = dt_beta / scale
    times = dt * np.arange(steps + 1)
    ref = unit_sphere(n)
    start = legendre(n, {l: amplitude * vp[0]}) if abs(vp[0]) > 1e-12 else ref
    runs = (
        simulate(
            params,
            start,
            legendre_field(start, {l: amplitude * vp[1]}),
            times,
            dt=dt,
            frozen=frozen,
        ),
        simulate(params, ref, np.zeros(n + 1), times, dt=dt, frozen=frozen),
    )
    k = int(fit_from * steps)
    amps = []
    for run in runs:  # the frames of the fit
        d = [shape_spectrum(r, z, l)[l] for r, z in zip(run.rho[k:], run.z[k:])]
        q = [field_spectrum(*f, l)[l] for f in zip(run.rho[k:], run.z[k:], run.phi[k:])]
        amps.append(up[0] * np.asarray(d) + up[1] * np.asarray(q))
    a = amps[0] - amps[1]
    slope = float(np.polyfit(times[k:], np.log(np.abs(a)), 1)[0])
    corrected = (1.0 - math.exp(-slope * dt)) / dt
    return {
        "l": l,
        "n": n,
        "dt": dt,
        "beta_plus": beta,
        "measured": slope,
        "measured_corrected": corrected,
        "rel_error": (slope - beta) / scale,
        "rel_error_corrected": (corrected - beta) / scale,
    }

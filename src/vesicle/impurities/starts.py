"""The starts and frame times of impurity runs: fields of Legendre modes on a contour,
the random noise start of Figs. 5-9 (Sec. 5) and its run (:func:`run_from_noise`).

φ = Σ_l ζ_l P_l(cos θ) with ∫φ dA = 0 exactly (Eq. 20), the uniform random amplitudes ζ_l
of the paper's start, the unit sphere of area 4π, and frame times resolving the early
growth and the late coarsening.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.special import eval_legendre

from vesicle.errors import ParameterError, check_finite, check_int, check_range
from vesicle.impurities.equations import conserve
from vesicle.impurities.parameters import ImpurityParams
from vesicle.impurities.run import ImpurityRun, simulate
from vesicle.impurities.spectra import polar_angles
from vesicle.model.geometry import Contour
from vesicle.model.shapes import check_n, sphere
from vesicle.model.units import AREA_SPHERE

__all__ = ["frame_times", "legendre_field", "noise_amplitudes", "run_from_noise", "unit_sphere"]


def legendre_field(contour: Contour, amplitudes: dict[int, float] | np.ndarray) -> np.ndarray:
    r"""φ_i = Σ_l ζ_l P_l(cos θ_i) at the nodes, θ_i the polar angle about the origin, shifted
    so that ∫φ dA = 0 exactly.

    ``amplitudes`` maps l → ζ_l, or is an array with ζ_l at index l.
    """
    if not isinstance(amplitudes, dict):
        amplitudes = dict(enumerate(np.asarray(amplitudes, dtype=float)))
    x = np.cos(polar_angles(contour.rho, contour.z)[1])
    phi = np.zeros_like(x)
    for l, c in amplitudes.items():
        check_int("l", l, 0, 400)
        c = check_finite(f"amplitude[{l}]", c)
        if c:
            phi = phi + c * eval_legendre(int(l), x)
    return conserve(contour.geometry(), phi)[0]


def noise_amplitudes(seed: int, l_noise: int = 32, amplitude: float = 1e-3) -> np.ndarray:
    """ζ_l, l = 0..l_noise: ζ_0 = 0 (zero mean) and ζ_l uniform in [−amplitude, amplitude]
    for 1 ≤ l ≤ l_noise, from ``np.random.default_rng(seed)`` (the start of Figs. 5-9)."""
    rng = np.random.default_rng(seed)
    out = np.zeros(l_noise + 1)
    out[1:] = rng.uniform(-amplitude, amplitude, size=l_noise)
    return out


def unit_sphere(n: int) -> Contour:
    """The sphere of :func:`vesicle.model.shapes.sphere`, scaled to discrete area 4π exactly."""
    c = sphere(n)
    k = math.sqrt(AREA_SPHERE / c.geometry().area)
    return Contour(c.rho * k, c.z * k)


def frame_times(t_end: float, n_frames: int, spacing: str = "log") -> np.ndarray:
    """Frame times in [0, t_end]: t = 0 and ``n_frames − 1`` times, geometric from
    1e-3 t_end (``"log"``, resolving both the fast early growth and the slow coarsening) or
    equally spaced (``"linear"``)."""
    t_end = check_range("t_end", t_end, 0.0, None, lo_open=True)
    n_frames = check_int("n_frames", n_frames, 2, 100000)
    if spacing == "log":
        rest = np.geomspace(1e-3 * t_end, t_end, n_frames - 1)
    elif spacing == "linear":
        rest = np.linspace(0.0, t_end, n_frames)[1:]
    else:
        raise ParameterError("spacing", spacing, "must be 'log' or 'linear'")
    return np.concatenate(([0.0], rest))


def run_from_noise(
    params: ImpurityParams,
    n: int = 120,
    t_end: float = 0.05,
    seed: int = 0,
    l_noise: int = 32,
    amplitude: float = 1e-3,
    n_frames: int = 201,
    *,
    method: str = "implicit",
    spacing: str = "log",
    **kwargs: Any,
) -> ImpurityRun:
    """The runs of Figs. 5-9: the unit sphere at N = ``n`` with φ = Σ_{l=1}^{l_noise} ζ_l P_l,
    ζ_l uniform in [−amplitude, amplitude] from ``np.random.default_rng(seed)``, evolved
    at fixed area and pressure to ``t_end`` with ``n_frames`` frames (see
    :func:`frame_times`); further keywords go to :func:`simulate`."""
    n = check_n(n)
    seed = check_int("seed", seed, 0)
    l_noise = check_int("l_noise", l_noise, 1, 400)
    amplitude = check_range("amplitude", amplitude, 0.0, 0.5)
    contour = unit_sphere(n)
    noise = noise_amplitudes(seed, l_noise, amplitude)
    phi = legendre_field(contour, noise)
    return simulate(
        params,
        contour,
        phi,
        frame_times(t_end, n_frames, spacing),
        method=method,
        seed=seed,
        init={"kind": "noise", "l_noise": l_noise, "amplitude": amplitude, "noise": noise},
        **kwargs,
    )

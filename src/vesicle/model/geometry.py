"""Geometry of an axisymmetric contour: curvatures (Eq. 8), the Laplace–Beltrami operator
(Eq. 9), area, volume, reduced volume and bending energy (Eq. 1).

The meridian (ρ_i, z_i), i = 0..N, runs from the bottom pole (ρ_0 = 0) to the top pole
(ρ_N = 0).  With u the node index, g = |r_u| is the metric (ds = g du), and

    t = (ρ_u, z_u)/g,      n = (z_u, −ρ_u)/g                          (Eq. 7, outward)
    C1 = z_s/ρ = z_u/(g ρ),  C2 = ρ_s z_ss − z_s ρ_ss = (ρ_u z_uu − z_u ρ_uu)/g³   (Eq. 8)
    H = C1 + C2,
    Δ̃f = ρ⁻¹ ∂_s(ρ ∂_s f) = f_ss + (ρ_s/ρ) f_s                          (Eq. 9)

with f_s = f_u/g, f_ss = (f_uu − f_u g_u/g)/g².  At a pole C1 → C2 and Δ̃f = 2 f_ss (f even),
the limits of the expressions above (C1 is extrapolated to the pole, see
:attr:`Geometry.c1`).  On a sphere of any radius R the discrete curvatures are 1/R to the
stencil's fourth-order accuracy.

Integrals over the surface, dA = 2πρ ds, use the fourth-order pole-aware weights of
:func:`vesicle.model.operators.odd_quadrature_weights`:

    A = 2π ∫ρ g du,   V = π ∫ρ² z_u du,   E = (1/8) ∫ ρ (H − c0)² g du   [8πκ]      (Eq. 1)

The bending energy is in units of 8πκ, so a sphere has E = 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from vesicle.model.operators import Stencils, apply, cumulative_integral, stencils
from vesicle.model.units import AREA_SPHERE, VOLUME_SPHERE


@dataclass(frozen=True)
class Contour:
    """A meridian of N+1 nodes from the bottom pole to the top pole."""

    rho: np.ndarray
    z: np.ndarray

    @property
    def n(self) -> int:
        return len(self.rho) - 1

    def geometry(self) -> Geometry:
        return Geometry(self.rho, self.z)


class Geometry:
    """All derived geometric quantities of a contour, computed once on demand.

    Parameters
    ----------
    rho, z : node coordinates, ρ_0 = ρ_N = 0 (the pole values are forced to zero).  They may
        also be 2-D, one contour per row: the node-wise quantities (curvatures, frame,
        Δ̃, velocities) are then computed for the whole batch at once (used to build
        Jacobians); the integrals are defined for a single contour only.
    """

    def __init__(self, rho: np.ndarray, z: np.ndarray):
        rho = np.array(rho, dtype=float)
        rho[..., 0] = 0.0
        rho[..., -1] = 0.0
        self.rho = rho
        self.z = np.asarray(z, dtype=float)
        self.n = rho.shape[-1] - 1
        self.ops: Stencils = stencils(self.n)

    # --- first and second derivatives in the node index u -----------------------------
    @cached_property
    def rho_u(self) -> np.ndarray:
        return apply(self.ops.d1o, self.rho)

    @cached_property
    def z_u(self) -> np.ndarray:
        return apply(self.ops.d1e, self.z)

    @cached_property
    def rho_uu(self) -> np.ndarray:
        return apply(self.ops.d2o, self.rho)

    @cached_property
    def z_uu(self) -> np.ndarray:
        return apply(self.ops.d2e, self.z)

    @cached_property
    def g(self) -> np.ndarray:
        """Metric |r_u| = ds/du."""
        return np.hypot(self.rho_u, self.z_u)

    @cached_property
    def g_u(self) -> np.ndarray:
        return (self.rho_u * self.rho_uu + self.z_u * self.z_uu) / self.g

    # --- frame (Eq. 7) -----------------------------------------------------------------
    @cached_property
    def normal(self) -> tuple[np.ndarray, np.ndarray]:
        """Outward normal n = (z_s, −ρ_s) as (n_ρ, n_z)."""
        return self.z_u / self.g, -self.rho_u / self.g

    @cached_property
    def tangent(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit tangent t = (ρ_s, z_s) as (t_ρ, t_z)."""
        return self.rho_u / self.g, self.z_u / self.g

    # --- curvatures (Eq. 8) ------------------------------------------------------------
    @cached_property
    def c2(self) -> np.ndarray:
        """Meridional curvature C2 = ρ_s z_ss − z_s ρ_ss."""
        return (self.rho_u * self.z_uu - self.z_u * self.rho_uu) / self.g**3

    @cached_property
    def c1(self) -> np.ndarray:
        """Azimuthal curvature C1 = z_s/ρ.

        At a pole C1 is the limit of z_s/ρ, an even function of u: it is extrapolated from
        nodes 1 and 2 as a linear function of u² (weights 4/3, −1/3; the error is O(Δs⁴) like
        the stencils', and every v_n still reaches only ±4 nodes), which keeps its
        truncation error smooth through the pole (imposing C1 = C2 there instead leaves a
        grid-scale kink in H that Δ̃H amplifies by 1/Δs²).
        """
        c1 = np.empty_like(self.rho)
        inner = (..., slice(1, self.n))
        c1[inner] = self.z_u[inner] / (self.g[inner] * self.rho[inner])
        c1[..., 0] = (4.0 * c1[..., 1] - c1[..., 2]) / 3.0
        c1[..., -1] = (4.0 * c1[..., -2] - c1[..., -3]) / 3.0
        return c1

    @cached_property
    def h(self) -> np.ndarray:
        """Mean curvature H = C1 + C2 (a sphere of radius R has H = 2/R)."""
        return self.c1 + self.c2

    @cached_property
    def gaussian(self) -> np.ndarray:
        """Gaussian curvature K = C1 C2."""
        return self.c1 * self.c2

    # --- operators -----------------------------------------------------------------------
    def ds(self, f: np.ndarray, parity: int = +1) -> np.ndarray:
        """∂f/∂s of a field of the given parity about the poles."""
        d1 = self.ops.d1e if parity > 0 else self.ops.d1o
        return apply(d1, f) / self.g

    def laplace_beltrami(self, f: np.ndarray) -> np.ndarray:
        """Δ̃f = ρ⁻¹ ∂_s(ρ ∂_s f) of an even field f (Eq. 9); 2 f_ss at the poles."""
        f_u = apply(self.ops.d1e, f)
        f_uu = apply(self.ops.d2e, f)
        g = self.g
        f_ss = (f_uu - f_u * self.g_u / g) / g**2
        out = np.empty_like(f_ss)
        inner = (..., slice(1, self.n))
        out[inner] = f_ss[inner] + self.rho_u[inner] * f_u[inner] / (
            self.rho[inner] * g[inner] ** 2
        )
        out[..., 0] = 2.0 * f_ss[..., 0]
        out[..., -1] = 2.0 * f_ss[..., -1]
        return out

    def integrate(self, f: np.ndarray) -> float:
        """∫ f dA = 2π ∫ f ρ ds over the closed surface, f an even field."""
        return 2.0 * math.pi * float(self.ops.w @ (f * self.rho * self.g))

    # --- global quantities ----------------------------------------------------------------
    @cached_property
    def area(self) -> float:
        """A = 2π ∫ ρ ds."""
        return 2.0 * math.pi * float(self.ops.w @ (self.rho * self.g))

    @cached_property
    def volume(self) -> float:
        """V = π ∫ ρ² z_s ds."""
        return math.pi * float(self.ops.w @ (self.rho**2 * self.z_u))

    @cached_property
    def reduced_volume(self) -> float:
        """v = V / (4π R_A³/3), R_A = √(A/4π)."""
        ra = math.sqrt(self.area / AREA_SPHERE)
        return self.volume / (VOLUME_SPHERE * ra**3)

    def energy(self, c0: float = 0.0) -> float:
        """Bending energy (κ/2)∫(H − c0)² dA of Eq. 1 in units of 8πκ (for a batch of
        contours, one per row, the array of their energies)."""
        e = ((self.rho * (self.h - c0) ** 2 * self.g) @ self.ops.w) / 8.0
        return float(e) if np.ndim(e) == 0 else e

    @cached_property
    def arclength(self) -> np.ndarray:
        """s_i = ∫_0^i g du (cumulative trapezoid)."""
        return cumulative_integral(self.g)

    @cached_property
    def chords(self) -> np.ndarray:
        """Lengths |r_{i+1} − r_i| of the N segments."""
        return np.hypot(np.diff(self.rho, axis=-1), np.diff(self.z, axis=-1))

    @property
    def pole_distance(self) -> float:
        """z_N − z_0."""
        return float(self.z[-1] - self.z[0])

    @property
    def equator_radius(self) -> float:
        """ρ at z = (z_0 + z_N)/2 on the contour, by cubic interpolation near the crossing
        (the node ρ_{N/2} for a mirror-symmetric shape)."""
        zc = 0.5 * (self.z[0] + self.z[-1])
        return float(radius_at_height(self.rho, self.z, zc))

    @property
    def max_radius(self) -> float:
        return float(np.max(self.rho))

    # --- gradients of the discrete constraints --------------------------------------------
    def area_gradient(self) -> tuple[np.ndarray, np.ndarray]:
        """(∂A/∂ρ_i, ∂A/∂z_i) of the discrete area, exact."""
        w = self.ops.w
        wr = w * self.rho / self.g
        gr = 2.0 * math.pi * (w * self.g + self.ops.d1o_t @ (wr * self.rho_u))
        gz = 2.0 * math.pi * (self.ops.d1e_t @ (wr * self.z_u))
        return gr, gz

    def volume_gradient(self) -> tuple[np.ndarray, np.ndarray]:
        """(∂V/∂ρ_i, ∂V/∂z_i) of the discrete volume, exact."""
        w = self.ops.w
        gr = 2.0 * math.pi * w * self.rho * self.z_u
        gz = math.pi * (self.ops.d1e_t @ (w * self.rho**2))
        return gr, gz


def radius_at_height(rho: np.ndarray, z: np.ndarray, zc: float) -> float:
    """ρ where the contour first crosses z = zc (linear interpolation between nodes; for a
    mirror-symmetric contour with N even the crossing is the node N/2)."""
    n = len(rho) - 1
    if n % 2 == 0 and abs(z[n // 2] - zc) < 1e-12 * max(1.0, abs(zc)):
        return float(rho[n // 2])
    d = z - zc
    idx = np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0]
    if len(idx) == 0:
        return float("nan")
    i = idx[len(idx) // 2]
    t = d[i] / (d[i] - d[i + 1])
    return float(rho[i] + t * (rho[i + 1] - rho[i]))

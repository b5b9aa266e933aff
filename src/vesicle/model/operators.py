"""Finite-difference operators on a pole-to-pole meridian, regular at both poles.

The contour is sampled at nodes i = 0..N, equally spaced in a parameter u (index units,
spacing 1), from the bottom pole (i = 0) to the top pole (i = N).  Regularity at a pole
means that, continued through the axis, ρ is odd and z even in u about each pole
(docs/numerics.md): a field is continued by *parity* +1 (even: z, H, Φ) or −1 (odd: ρ).
With this reflection every node, the poles included, gets a centred five-point stencil:

    f'_i  ≈ ( f_{i-2} − 8 f_{i-1} + 8 f_{i+1} − f_{i+2}) / 12,
    f''_i ≈ (−f_{i-2} + 16 f_{i-1} − 30 f_i + 16 f_{i+1} − f_{i+2}) / 12,

both fourth order.  Differentiation flips parity.  The operators are sparse (N+1)×(N+1)
matrices, so their transposes (needed for exact gradients of discrete functionals) come
free.

Integrals ∫_0^N f du of a field that is odd about both poles (ρ times an even field: every
area or volume integrand) use the trapezoid rule with Gregory end corrections derived
from the same reflected stencil; the rule is fourth order and its weights are positive
and local (:func:`odd_quadrature_weights`).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.sparse as sp

#: half-width of every stencil used on the contour: one derivative reaches ±2 nodes
STENCIL_HALF_WIDTH = 2

_D1 = np.array([1.0, -8.0, 0.0, 8.0, -1.0]) / 12.0
_D2 = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / 12.0


def _reflect(k: int, n: int) -> tuple[int, float]:
    """Map a stencil position k (possibly a ghost, k < 0 or k > n) to a node and a sign factor
    carrying the reflection; the sign is applied as parity**reflections by the caller."""
    reflections = 0
    while k < 0 or k > n:
        k = -k if k < 0 else 2 * n - k
        reflections += 1
    return k, reflections


@lru_cache(maxsize=64)
def stencil_matrix(n: int, order: int, parity: int) -> sp.csr_matrix:
    """Sparse matrix of the ``order``-th derivative (1 or 2) in u on nodes 0..n of a field of
    the given ``parity`` (+1 even, −1 odd) about both poles."""
    if n < 2 * STENCIL_HALF_WIDTH:
        raise ValueError(f"need at least {2 * STENCIL_HALF_WIDTH} intervals, got N={n}")
    coeffs = _D1 if order == 1 else _D2
    rows, cols, vals = [], [], []
    for i in range(n + 1):
        for off, c in zip(range(-2, 3), coeffs):
            if c == 0.0:
                continue
            j, nref = _reflect(i + off, n)
            rows.append(i)
            cols.append(j)
            vals.append(c * parity**nref)
    m = sp.csr_matrix((vals, (rows, cols)), shape=(n + 1, n + 1))
    m.sum_duplicates()
    return m


@lru_cache(maxsize=64)
def odd_quadrature_weights(n: int) -> np.ndarray:
    """Weights w_i with Σ w_i f_i ≈ ∫_0^n f du for f odd about both ends (f_0 = f_n = 0).

    Euler–Maclaurin: ∫ = T − (f'(n) − f'(0))/12 + O(h⁴), T the trapezoid sum.  With f'
    from the reflected five-point stencil, f'(0) = (16 f_1 − 2 f_2)/12 and
    f'(n) = (2 f_{n−2} − 16 f_{n−1})/12, which gives w_1 = w_{n−1} = 1 + 1/9 and
    w_2 = w_{n−2} = 1 − 1/72, and 1 elsewhere: a fourth-order rule.
    """
    w = np.ones(n + 1)
    w[0] = w[n] = 0.5
    w[1] += 16.0 / 144.0
    w[n - 1] += 16.0 / 144.0
    w[2] -= 2.0 / 144.0
    w[n - 2] -= 2.0 / 144.0
    return w


def apply(m: sp.csr_matrix, f: np.ndarray) -> np.ndarray:
    """m applied along the last axis of f (one contour, or a batch of contours as rows)."""
    return m @ f if f.ndim == 1 else (m @ f.T).T


def cumulative_integral(f: np.ndarray) -> np.ndarray:
    """(F)_i = ∫_0^i f du by the cumulative trapezoid rule (second order; used only for the
    gauge velocity of Eq. 10 and for arclength bookkeeping)."""
    out = np.empty_like(f)
    out[0] = 0.0
    np.cumsum(0.5 * (f[1:] + f[:-1]), out=out[1:])
    return out


class Stencils:
    """The four derivative matrices for a given N (first and second, even and odd fields)."""

    __slots__ = ("d1e", "d1e_t", "d1o", "d1o_t", "d2e", "d2o", "n", "w")

    def __init__(self, n: int):
        self.n = n
        self.d1e = stencil_matrix(n, 1, +1)
        self.d1o = stencil_matrix(n, 1, -1)
        self.d2e = stencil_matrix(n, 2, +1)
        self.d2o = stencil_matrix(n, 2, -1)
        self.d1e_t = self.d1e.T.tocsr()
        self.d1o_t = self.d1o.T.tocsr()
        self.w = odd_quadrature_weights(n)


@lru_cache(maxsize=64)
def stencils(n: int) -> Stencils:
    """Cached :class:`Stencils` for N intervals."""
    return Stencils(n)

r"""Bordered banded linear systems: LU in LAPACK band storage plus a Schur complement.

A matrix

.. math::  A = \begin{pmatrix} B & C \\ D & E \end{pmatrix}

whose leading n × n block B becomes banded once its rows and columns are sorted by the
node they belong to (a residual whose rows reach a few nodes either side), bordered by m
dense columns C and rows D (multipliers and global constraints, m ≪ n).  B is factorised
with partial pivoting in band storage (LAPACK ``dgbtrf``/``dgbtrs``: O(n k²) work for
half-bandwidth k, against a general sparse LU whose set-up alone costs more at n of a few
hundred), and the border by the Schur complement S = E − D B⁻¹ C (m × m):

    x0 = B⁻¹ r,   λ = S⁻¹ (c − D x0),   x = x0 − B⁻¹C λ.

This needs B itself regular, not only A: it is for systems where B carries a regular part
of its own (the M/Δt of a linearly implicit step).  A singular B or S raises
:class:`RuntimeError`, like :func:`scipy.sparse.linalg.splu`.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

__all__ = ["BandPattern", "BorderedLU"]


class BandPattern:
    """The permutation and bandwidths of the leading block B.

    Parameters
    ----------
    row_key, col_key : a sort key for each of the n rows and n unknowns of B (the node,
        then the field); rows and unknowns are reordered by it (stable sort).
    rows, cols : the positions (original indices) of every entry that can be nonzero.
    """

    def __init__(self, row_key, col_key, rows, cols):
        row_key = np.asarray(row_key, dtype=float)
        col_key = np.asarray(col_key, dtype=float)
        if row_key.shape != col_key.shape or row_key.ndim != 1:
            raise ValueError("row_key and col_key must be 1-D of the same length")
        self.n = len(row_key)
        self.row_order = np.argsort(row_key, kind="stable")
        self.col_order = np.argsort(col_key, kind="stable")
        self.row_pos = np.empty(self.n, dtype=np.intp)
        self.row_pos[self.row_order] = np.arange(self.n)
        self.col_pos = np.empty(self.n, dtype=np.intp)
        self.col_pos[self.col_order] = np.arange(self.n)
        pi = self.row_pos[np.asarray(rows)]
        pj = self.col_pos[np.asarray(cols)]
        self.kl = int(max(np.max(pi - pj), 0))
        self.ku = int(max(np.max(pj - pi), 0))
        self.ldab = 2 * self.kl + self.ku + 1

    def index(self, rows, cols) -> np.ndarray:
        """Flat indices into a (ldab, n) band array (:meth:`zeros`) of the entries (rows,
        cols) of B; raises ValueError for an entry outside the band."""
        pi = self.row_pos[np.asarray(rows)]
        pj = self.col_pos[np.asarray(cols)]
        d = pi - pj
        if np.any(d > self.kl) or np.any(-d > self.ku):
            raise ValueError("entry outside the band")
        return (self.kl + self.ku + d) * self.n + pj

    def zeros(self) -> np.ndarray:
        """An empty band array (LAPACK storage with the kl rows of fill-in on top)."""
        return np.zeros((self.ldab, self.n))

    def dense(self, ab: np.ndarray) -> np.ndarray:
        """B as a dense matrix in the original order (for checks)."""
        out = np.zeros((self.n, self.n))
        off = self.kl + self.ku
        for pj in range(self.n):
            lo, hi = max(0, pj - self.ku), min(self.n, pj + self.kl + 1)
            for pi in range(lo, hi):
                out[self.row_order[pi], self.col_order[pj]] = ab[off + pi - pj, pj]
        return out


class BorderedLU:
    """The factorisation of [[B, C], [D, E]] (module docstring), with :meth:`solve`.

    Parameters
    ----------
    pattern : the :class:`BandPattern` of B.
    ab : B in band storage (:meth:`BandPattern.zeros`); overwritten by its LU.
    c : (n, m) border columns, rows in the original order.
    d : (m, n) border rows, columns in the original order.
    e : (m, m) corner (default zero).
    """

    def __init__(self, pattern: BandPattern, ab: np.ndarray, c, d, e=None):
        self.pattern = pattern
        p = pattern
        self.lu, self.piv, info = lapack.dgbtrf(ab, p.kl, p.ku, overwrite_ab=1)
        if info != 0:
            raise RuntimeError(f"banded LU: matrix is exactly singular (info {info})")
        c = np.asarray(c, dtype=float).reshape(p.n, -1)
        self.m = c.shape[1]
        self.d = np.asarray(d, dtype=float).reshape(self.m, p.n)
        e = np.zeros((self.m, self.m)) if e is None else np.asarray(e, dtype=float)
        self.b_inv_c = self._solve_b(c)
        s = e - self.d @ self.b_inv_c
        if not np.all(np.isfinite(s)):
            raise RuntimeError("banded LU: border not finite")
        try:
            self.s_inv = np.linalg.inv(s)
        except np.linalg.LinAlgError as exc:
            raise RuntimeError(f"banded LU: singular border ({exc})") from exc

    def _solve_b(self, rhs: np.ndarray) -> np.ndarray:
        p = self.pattern
        x, info = lapack.dgbtrs(self.lu, p.kl, p.ku, rhs[p.row_order], self.piv)
        if info != 0:
            raise RuntimeError(f"banded solve failed (info {info})")
        return x[p.col_pos]

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """x with A x = rhs (rhs of length n + m: B's rows, then the border rows)."""
        rhs = np.asarray(rhs, dtype=float)
        n = self.pattern.n
        x0 = self._solve_b(rhs[:n, None])[:, 0]
        lam = self.s_inv @ (rhs[n:] - self.d @ x0)
        return np.concatenate((x0 - self.b_inv_c @ lam, lam))

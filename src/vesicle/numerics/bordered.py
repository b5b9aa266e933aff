"""Bordered sparse matrices, their scaled sparse LU, determinant signs and null vectors.

The linear algebra of the continuation engine (:mod:`vesicle.numerics.continuation`) and of
the two-parameter systems (:mod:`vesicle.numerics.two_parameter`); no equation of the paper.

* :func:`bordered`: the (m+1)² matrix [[A, col], [rowᵀ]], e.g. F_x bordered by F_λ and the
  arclength row of the corrector (Govaerts 2000, Ch. 3);
* :class:`ScaledLU` (:func:`factorised`): the sparse LU of a matrix with its rows and
  columns scaled by powers of 2, and the sign of its determinant;
* :func:`det_sign`: the sign of det A from the factors of :func:`scipy.sparse.linalg.splu`
  (the orientation of a branch's tangent, Allgower & Georg 1990, Sec. 8.1);
* :func:`null_vector`: the right null vector of a singular F_x, optionally within a
  symmetry sector, from a bordered system (Govaerts 2000, Sec. 3.2).

References
    E. L. Allgower and K. Georg, *Numerical Continuation Methods*, Springer (1990).
    W. J. F. Govaerts, *Numerical Methods for Bifurcations of Dynamical Equilibria*, SIAM
    (2000), Ch. 3 (bordered matrices).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["ScaledLU", "bordered", "det_sign", "factorised", "null_vector"]


def bordered(a: sp.spmatrix, col: np.ndarray, row: np.ndarray) -> sp.csc_matrix:
    """The (m+1)² matrix [[A, col], [rowᵀ]] for an (m, m) A and a row of length m+1, as
    CSC (zero entries of the border are not stored)."""
    m = a.shape[0]
    coo = a.tocoo() if sp.issparse(a) else sp.coo_matrix(a)
    ic = np.flatnonzero(col)
    ir = np.flatnonzero(row)
    rows = np.concatenate((coo.row, ic, np.full(ir.size, m)))
    cols = np.concatenate((coo.col, np.full(ic.size, m), ir))
    vals = np.concatenate((coo.data, col[ic], row[ir]))
    return sp.csc_matrix((vals, (rows, cols)), shape=(m + 1, m + 1))


class ScaledLU:
    """The sparse LU of A with its rows and then its columns scaled to a largest entry of
    about 1 (by powers of 2, which round nothing): M = D_r A D_c is factorised by
    :func:`scipy.sparse.linalg.splu`, and A x = b is solved as x = D_c M⁻¹ D_r b (Aᵀ x = b
    as x = D_r M⁻ᵀ D_c b).  The Jacobians of the vesicle's equations hold rows of sizes from
    1 (the constraints) to 1/Δs⁴ (the bending rows at the shortest chords): unscaled their
    condition number reaches 1e16 at N = 120, and the tangent of a branch and every
    quantity taken along it change by parts in 1e4 when the state moves by 1e-12; scaled,
    by parts in 1e8.  det A has the sign of det M (the scales are positive).  The scales
    are applied to the stored entries of the CSC matrix (no sparse products)."""

    def __init__(self, a: sp.spmatrix):
        a = a if sp.isspmatrix_csc(a) else sp.csc_matrix(a)
        a.sum_duplicates()
        n_rows, n_cols = a.shape
        cols = np.repeat(np.arange(n_cols), np.diff(a.indptr))
        mag = np.abs(a.data)
        row_max = np.zeros(n_rows)
        np.maximum.at(row_max, a.indices, mag)
        self.dr = _power_of_two_inverse(row_max)
        data = a.data * self.dr[a.indices]
        col_max = np.zeros(n_cols)
        np.maximum.at(col_max, cols, np.abs(data))
        self.dc = _power_of_two_inverse(col_max)
        data *= self.dc[cols]
        self.lu = spla.splu(sp.csc_matrix((data, a.indices, a.indptr), shape=a.shape))

    def solve(self, b: np.ndarray, trans: str = "N") -> np.ndarray:
        if trans == "N":
            return self.dc * self.lu.solve(self.dr * b)
        return self.dr * self.lu.solve(self.dc * b, trans=trans)

    @property
    def sign(self) -> int:
        """The sign of det A."""
        return det_sign(self.lu)


def _power_of_two_inverse(x: np.ndarray) -> np.ndarray:
    """2^−round(log2 x) for x > 0 (1 where x is 0): a scale that makes x about 1."""
    out = np.ones_like(x)
    pos = x > 0
    out[pos] = np.exp2(-np.round(np.log2(x[pos])))
    return out


def factorised(a: sp.spmatrix) -> ScaledLU:
    """:class:`ScaledLU` of A (raises as ``splu`` does for a singular matrix)."""
    return ScaledLU(a)


def _parity(perm: np.ndarray) -> int:
    """The sign (±1) of a permutation given as an index array."""
    seen = np.zeros(perm.size, dtype=bool)
    transpositions = 0
    for start in range(perm.size):
        length = 0
        j = start
        while not seen[j]:
            seen[j] = True
            j = perm[j]
            length += 1
        transpositions += max(length - 1, 0)
    return -1 if transpositions % 2 else 1


def det_sign(lu: spla.SuperLU) -> int:
    """The sign of det A from ``splu(A)``: Pr A Pc = L U with L unit lower triangular."""
    d = lu.U.diagonal()
    sign = int(np.prod(np.sign(d)))
    return sign * _parity(lu.perm_r) * _parity(lu.perm_c)


def _sector(jac: sp.spmatrix, basis, left_basis):
    """F_x restricted to a sector: Lᵀ F_x Q (L = Q unless given), as CSC."""
    if basis is None:
        return sp.csc_matrix(jac)
    q = sp.csc_matrix(basis)
    left = q if left_basis is None else sp.csc_matrix(left_basis)
    return sp.csc_matrix(left.T @ jac @ q)


def null_vector(jac: sp.spmatrix, basis=None, left_basis=None, seed: int = 0) -> np.ndarray:
    """The right null vector φ of F_x (unit 2-norm), optionally within a sector.

    Solves the bordered system [[A, b], [cᵀ, 0]] [v; g] = [0; 1] for A = Lᵀ F_x Q, which is
    regular when A has a one-dimensional null space and b, c are not orthogonal to its left
    and right null vectors (Govaerts 2000, Sec. 3.2); then v spans the null space of A up
    to O(g).  One refinement with c = v and b = the left null vector (from the transposed
    solve of the same LU) makes the borders nearly optimal.  Returns Q v (the vector in
    the full space), unit, its largest-magnitude entry positive (a reproducible sign).

    Parameters
    ----------
    jac : F_x at the (located) singular point, (n, n) sparse.
    basis : (n, m) matrix whose columns span the sector (e.g. the mirror-antisymmetric
        combinations of unknowns); None for the whole space.
    left_basis : (n, m) matrix spanning the sector of the equations, if the rows map under
        the symmetry differently from the unknowns; default ``basis``.
    seed : the seed of the first, random borders.
    """
    a = _sector(jac, basis, left_basis)
    m = a.shape[0]
    rng = np.random.default_rng(seed)
    b = rng.standard_normal(m)
    c = rng.standard_normal(m)
    rhs = np.zeros(m + 1)
    rhs[-1] = 1.0
    for _ in range(2):
        lu = factorised(bordered(a, b, np.append(c, 0.0)))
        v = lu.solve(rhs)[:m]
        w = lu.solve(rhs, trans="T")[:m]
        c = v / np.linalg.norm(v)
        b = w / np.linalg.norm(w)
    phi = c if basis is None else np.asarray(sp.csc_matrix(basis) @ c).ravel()
    phi = phi / np.linalg.norm(phi)
    return phi if phi[np.argmax(np.abs(phi))] > 0 else -phi

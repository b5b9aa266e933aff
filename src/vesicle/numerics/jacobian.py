"""Coloured finite-difference Jacobians of banded residuals.

A residual whose row attached to node i depends only on unknowns of nodes within
``band`` of i has a Jacobian that is recovered from one residual evaluation per colour:
unknowns of the same field whose nodes are 2·band + 1 apart never share a row (Curtis,
Powell and Reid).  With F fields that is F (2 band + 1) evaluations, whatever N.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np


def colour_groups(
    row_node: np.ndarray, fields: Sequence[tuple[int, int, int]], band: int
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Colour groups of a banded residual.

    Parameters
    ----------
    row_node : node each residual row is attached to.
    fields : for each per-node field, (first node, last node, offset of its first unknown
        in the unknown vector).
    band : rows of node i depend on unknowns of nodes i−band..i+band only.

    Returns
    -------
    list of (unknowns perturbed together, rows they reach, the column of each such row),
    cached per (row_node, fields, band): a new list of shared arrays, not to be changed.
    """
    row_node = np.asarray(row_node)
    key = (row_node.tobytes(), row_node.dtype.str, tuple(map(tuple, fields)), int(band))
    hit = _GROUPS.get(key)
    if hit is None:
        hit = _colour_groups(row_node, fields, band)
        if len(_GROUPS) >= _GROUPS_KEPT:
            _GROUPS.pop(next(iter(_GROUPS)))
        _GROUPS[key] = hit
    return list(hit)


#: colour groups computed, by their arguments (:func:`colour_groups`)
_GROUPS: dict = {}
_GROUPS_KEPT = 64


def _colour_groups(row_node, fields, band):
    period = 2 * band + 1
    groups = []
    i = row_node
    for lo, hi, off in fields:
        nodes_all = np.arange(lo, hi + 1)
        for k in range(period):
            nodes = nodes_all[nodes_all % period == k]
            if len(nodes) == 0:
                continue
            j = i + ((k - i) % period)
            j = np.where(j > i + band, j - period, j)
            ok = (j >= lo) & (j <= hi)
            rows = np.nonzero(ok)[0]
            groups.append((off + (nodes - lo), rows, off + (j[ok] - lo)))
    return groups


def banded_fd(
    fun: Callable[[np.ndarray], np.ndarray],
    y: np.ndarray,
    f0: np.ndarray,
    groups: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
    eps: float = 1e-7,
    central: bool = True,
    batched: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rows, cols, values) of the banded part of ∂fun/∂y by central (or forward)
    differences of step ``eps``.

    For a curvature-driven residual a node displacement ε changes the curvature by about
    ε/Δs², so the relative truncation error of a difference quotient is (ε/Δs²)² for central
    differences, against a round-off error of about 1e-15/ε: ε ≈ 1e-6 Δs balances them.

    With ``batched`` the perturbed states are stacked as rows and ``fun`` is called once on
    the whole stack (it must then accept 2-D input, one state per row).
    """
    if batched:
        k = len(groups)
        yb = np.repeat(y[None, :], 2 * k if central else k, axis=0)
        for g, (cols_pert, _, _) in enumerate(groups):
            yb[g, cols_pert] += eps
            if central:
                yb[k + g, cols_pert] -= eps
        fb = fun(yb)
        diffs = (fb[:k] - fb[k:]) / (2.0 * eps) if central else (fb - f0[None, :]) / eps
    rows_all, cols_all, vals_all = [], [], []
    for g, (cols_pert, rows, cols) in enumerate(groups):
        if batched:
            d = diffs[g]
        elif central:
            yp = y.copy()
            yp[cols_pert] += eps
            ym = y.copy()
            ym[cols_pert] -= eps
            d = (fun(yp) - fun(ym)) / (2.0 * eps)
        else:
            yp = y.copy()
            yp[cols_pert] += eps
            d = (fun(yp) - f0) / eps
        rows_all.append(rows)
        cols_all.append(cols)
        vals_all.append(d[rows])
    return np.concatenate(rows_all), np.concatenate(cols_all), np.concatenate(vals_all)

"""Tie-breaks and sign conventions on floats that do not depend on the last bits.

Two entries that are equal in exact arithmetic come out of an SVD, an eigensolver or a sum of
products equal only to rounding, and which of them is larger then changes with the BLAS, the
CPU or the numpy version. Every choice robojac makes from float comparisons (which component
of a singular vector is made positive, which joint is the most influential, in which order
terms are listed) goes through these helpers: entries within a tolerance of each other count as
tied, and a tie goes to the first entry.
"""

from __future__ import annotations

import numpy as np

TIE_RTOL = 1e-9
"""Entries closer than this, relative to the largest magnitude, count as tied [-]."""


def _tolerance(v: np.ndarray, rtol: float, atol: float) -> float:
    finite = np.abs(v[np.isfinite(v)])
    scale = float(np.max(finite)) if finite.size else 0.0
    return atol + rtol * scale


def first_max_index(values, rtol: float = TIE_RTOL, atol: float = 0.0) -> int:
    """Index of the first entry within ``atol + rtol * max|values|`` of the maximum (NaN
    entries are ignored; all NaN gives 0)."""
    v = np.asarray(values, dtype=float).ravel()
    if v.size == 0:
        raise ValueError("first_max_index of an empty array")
    if np.all(np.isnan(v)):
        return 0
    top = float(np.nanmax(v))
    if top == np.inf:
        return int(np.flatnonzero(v == top)[0])
    return int(np.flatnonzero(v >= top - _tolerance(v, rtol, atol))[0])


def first_min_index(values, rtol: float = TIE_RTOL, atol: float = 0.0) -> int:
    """Index of the first entry within ``atol + rtol * max|values|`` of the minimum (NaN
    entries are ignored; all NaN gives 0)."""
    v = np.asarray(values, dtype=float).ravel()
    if v.size == 0:
        raise ValueError("first_min_index of an empty array")
    return first_max_index(-v, rtol, atol)  # negation keeps NaN, |v| and so the tolerance


def order_descending(values, rtol: float = TIE_RTOL, atol: float = 0.0) -> np.ndarray:
    """Indices ordering ``values`` from largest to smallest. Entries closer than
    ``atol + rtol * max|values|`` to their neighbour in that order are tied and keep their
    index order."""
    return _order(-np.asarray(values, dtype=float).ravel(), rtol, atol)


def order_ascending(values, rtol: float = TIE_RTOL, atol: float = 0.0) -> np.ndarray:
    """Indices ordering ``values`` from smallest to largest, ties (as for
    :func:`order_descending`) in index order."""
    return _order(np.asarray(values, dtype=float).ravel(), rtol, atol)


def _order(v: np.ndarray, rtol: float, atol: float) -> np.ndarray:
    order = np.argsort(v, kind="stable")
    if v.size < 2:
        return order
    step = np.diff(v[order])
    gaps = (step > _tolerance(v, rtol, atol)) | ~np.isfinite(step)  # NaN, inf - inf: no tie
    group = np.concatenate([[0], np.cumsum(gaps)])
    return order[np.lexsort((order, group))]


def canonical_sign(vec, rtol: float = TIE_RTOL) -> np.ndarray:
    """``vec`` or ``-vec``, whichever makes its first entry of largest magnitude (ties within
    ``rtol`` of the largest) positive; no ``-0.0`` in the result."""
    v = np.asarray(vec, dtype=float)
    if v.size == 0:
        return v.copy()
    i = first_max_index(np.abs(v), rtol)
    out = v if v.ravel()[i] >= 0 else -v
    return out + 0.0

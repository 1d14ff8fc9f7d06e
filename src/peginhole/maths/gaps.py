"""Runs of missing frames in a sequence: finding them, splitting at long ones."""

from __future__ import annotations

import numpy as np


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Half-open ``[start, stop)`` index runs where the boolean ``mask (F,)`` is True."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(m.astype(np.int8)))
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))


def segments_between_long_gaps(valid: np.ndarray, max_gap: int) -> list[tuple[int, int]]:
    """Split a sequence at gaps longer than ``max_gap`` frames.

    Parameters
    ----------
    valid : (F,) bool, frames with a usable measurement.
    max_gap : longest run of invalid frames kept inside a segment (to be interpolated).

    Returns
    -------
    Half-open ``[start, stop)`` runs that begin and end on valid frames and contain no
    invalid run longer than ``max_gap``; leading and trailing invalid frames are left
    out.
    """
    valid = np.asarray(valid, dtype=bool)
    if not valid.any():
        return []
    first = int(np.argmax(valid))
    last = len(valid) - int(np.argmax(valid[::-1]))
    cuts = [(a, b) for a, b in true_runs(~valid[first:last]) if b - a > max_gap]
    segments, start = [], first
    for a, b in cuts:
        segments.append((start, first + a))
        start = first + b
    segments.append((start, last))
    return segments

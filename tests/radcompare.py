"""Radiance's own picture comparison (src/util/radcompare.c real_check), for
tests: per pixel, the mean of RGB and then the dominant channel, relative
error |a-b| / max(rel_floor, (|a|+|b|)/2); every error <= max_err and their
RMS <= rms.  Radiance's test suite uses -rel 0.007 -rms 0.1 -max 1.5."""

from __future__ import annotations

import numpy as np


def errors(a: np.ndarray, b: np.ndarray, rel_floor: float = 0.007) -> np.ndarray:
    """Per-pixel error, the larger of the RGB-mean and dominant-channel ones."""
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    ma, mb = a.mean(-1), b.mean(-1)
    e1 = np.abs(ma - mb) / np.maximum(rel_floor, 0.5 * (np.abs(ma) + np.abs(mb)))
    k = np.argmax(np.abs(a) + np.abs(b), axis=-1)[..., None]
    ca = np.take_along_axis(a, k, -1)[..., 0]
    cb = np.take_along_axis(b, k, -1)[..., 0]
    e2 = np.abs(ca - cb) / np.maximum(rel_floor, 0.5 * (np.abs(ca) + np.abs(cb)))
    return np.maximum(e1, e2)


def shifted_errors(a: np.ndarray, b: np.ndarray, rel_floor: float = 0.007) -> np.ndarray:
    """Per-pixel error of a against the best of b's pixel and its 8 neighbours: an edge that crosses a pixel
    centre a fraction of a pixel away from b's (float32 against Radiance's doubles) costs nothing, a wrong
    value still does."""
    h, w = a.shape[:2]
    pad = np.pad(np.asarray(b), ((1, 1), (1, 1), (0, 0)), mode="edge")
    return np.min([errors(a, pad[1 + dy:1 + dy + h, 1 + dx:1 + dx + w], rel_floor)
                   for dy in (-1, 0, 1) for dx in (-1, 0, 1)], axis=0)


def check(a, b, rel_floor=0.007, rms=0.1, max_err=1.5, edge_shift=False) -> tuple[bool, str]:
    """(passes, a one-line summary) as radcompare would judge the pair; with ``edge_shift`` the largest
    error is taken over shifted_errors (the RMS still over errors)."""
    if a.shape != b.shape:
        return False, f"sizes differ: {a.shape} vs {b.shape}"
    e = errors(a, b, rel_floor)
    r = float(np.sqrt(np.mean(e * e)))
    if edge_shift:
        e = shifted_errors(a, b, rel_floor)
    m = float(e.max())
    ok = r <= rms and m <= max_err
    return ok, f"rms {r:.4f} (<= {rms}), max {m:.3f} (<= {max_err}) at {np.unravel_index(e.argmax(), e.shape)}"


def mean_radiance(img) -> np.ndarray:
    return np.asarray(img, np.float64).reshape(-1, 3).mean(axis=0)


def assert_matches(ours, theirs, mean_tol=0.01, per_pixel=True, edge_shift=False):
    """Mean radiance within ``mean_tol`` in every channel and, with ``per_pixel``, radcompare's test (its
    largest error over shifted_errors with ``edge_shift``); returns the two mean radiances."""
    assert ours.shape == theirs.shape, f"sizes differ: {ours.shape} vs {theirs.shape}"
    m1, m2 = mean_radiance(ours), mean_radiance(theirs)
    assert np.all(np.abs(m1 - m2) <= mean_tol * np.maximum(m2, 1e-9)), f"mean {m1} vs rpict {m2}"
    if per_pixel:
        ok, msg = check(ours, theirs, edge_shift=edge_shift)
        assert ok, msg
    return m1, m2

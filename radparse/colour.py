"""Radiance's standard RGB primaries and their CIE XYZ matrices (common/color.h STDPRIMS, spec_rgb.c
compxyz2rgbmat): the RGB of pictures and materials, with an equal-energy white (RGB 1 1 1 is XYZ 1 1 1)."""

from __future__ import annotations

import numpy as np

STDPRIMS = (0.640, 0.330, 0.290, 0.600, 0.150, 0.060, 1 / 3, 1 / 3)


def rgb2xyz_matrix(prims=STDPRIMS) -> np.ndarray:
    """The matrix taking RGB of primaries ``prims`` (red, green, blue, white chromaticities) to CIE XYZ."""
    rx, ry, gx, gy, bx, by, wx, wy = prims
    cols = np.array([[x / y, 1.0, (1 - x - y) / y] for x, y in ((rx, ry), (gx, gy), (bx, by))]).T
    white = np.array([wx / wy, 1.0, (1 - wx - wy) / wy])
    return cols * np.linalg.solve(cols, white)

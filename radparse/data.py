"""Radiance data files (common/data.c ``getdata``), for brightdata and colordata patterns.

The format::

    N                       number of dimensions (1 to 5)
    beg0 end0 n0            each dimension: evenly spaced from beg to end,
    ...                     or "0 0 n p0 p1 .. pn-1" for n given (monotonic) points
    values ...              n0 x n1 x ... values, the last dimension changing fastest

``#`` starts a comment to the end of the line (fgetval.c).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from .errors import RadError, RadSystemError

MAXDDIM = 5


@dataclass
class DataDim:
    org: float
    siz: float                     # end - org (for given points: last - first)
    ne: int
    points: np.ndarray | None      # the given points, or None for even spacing


@dataclass
class DataArray:
    name: str
    dims: list[DataDim]
    values: np.ndarray             # float32, flattened, last dimension fastest

    @property
    def nd(self) -> int:
        return len(self.dims)


def _words(text: str):
    for line in text.splitlines():
        k = line.find("#")
        if k >= 0:
            line = line[:k]
        yield from line.split()


def read_data(dname: str, searchpath: str | None = None, cwd: str | None = None) -> DataArray:
    """getdata: the data file ``dname``, found through RAYPATH."""
    from .instance import getpath, getrlibpath
    path = getpath(dname, getrlibpath() if searchpath is None else searchpath, os.R_OK, cwd=cwd)
    if path is None:
        raise RadSystemError(f'cannot find data file "{dname}"')
    with open(path, encoding="latin-1") as f:
        words = _words(f.read())

    def scanerr(eof: bool):
        return RadError(f'{"unexpected EOF" if eof else "bad format"} in data file "{path}"')

    def num(kind):
        try:
            w = next(words)
        except StopIteration:
            raise scanerr(True) from None
        try:
            if kind is int:
                if not w.lstrip("+-").isdigit():
                    raise ValueError
                return int(w)
            return float(np.float32(float(w)))
        except ValueError:
            raise scanerr(False) from None

    nd = num(int)
    if nd <= 0 or nd > MAXDDIM:
        raise RadError(f'bad number of dimensions for "{dname}"')
    dims = []
    size = 1
    for _ in range(nd):
        org, end, ne = num(float), num(float), num(int)
        if ne < 2:
            raise scanerr(False)
        size *= ne
        siz = float(np.float32(end - org))
        pts = None
        if siz == 0.0:
            pts = np.array([num(float) for _ in range(ne)], np.float32)
            d = np.diff(pts)
            if np.any((d[:-1] > 0) != (d[1:] > 0)):
                raise scanerr(False)
            org, siz = float(pts[0]), float(pts[-1] - pts[0])
        dims.append(DataDim(org, siz, ne, pts))
    values = np.array([num(float) for _ in range(size)], np.float32)
    return DataArray(dname, dims, values)

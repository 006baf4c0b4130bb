"""Virtual light sources: the light sources seen in planar mirrors, for -dr
(rt/virtuals.c markvirtuals, addvirtuals, vproject, makevsrc, getdisk, and
m_mirror.c's mir_proj and mirrorproj).

Each source in front of a mirror polygon gets a virtual copy reflected
through the mirror's plane; a copy may itself be reflected by another mirror,
to -dr levels.  Direct lighting samples a virtual source as any other (its
partition, solid angle and coefficient from the reflected geometry); its
shadow ray must reach the mirror polygon it was made by, is reflected there
(the mirror's colour and patterns) and goes on to the source it was made from
(direct.py's ``source_seen``).

Left out, as they only cull (Radiance's results without them are the same
up to its sampling): the spot cones makevsrc gives each virtual source toward
its mirror (commonspot, checkspot) and vstestvis's pretest (-dp), which drops
a virtual source its samples find wholly blocked and skips the shadow test of
one they find wholly visible; every shadow ray is traced here.  A mirror
inside an instance or mesh makes no virtual source (markvirtuals reads only
the top-level objects)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from radparse import otypes as ot

FTINY = 1e-6
SU, SV, SW = 0, 1, 2


@dataclass
class Relay:
    """A mirror polygon that can relay light (a virtual source object)."""
    obj: int                # its object
    mat: int                # the mirror's material row
    normal: np.ndarray      # getplaneq: the plane's unit normal and offset (normal . x = offset)
    offset: float
    centre: np.ndarray      # getmaxdisk: centre and squared radius of its disk
    rad2: float


@dataclass
class Virtual:
    """One virtual source: the reflected geometry of source ``of`` (a real source's index, or
    nreal + a virtual's index), made by ``relay``."""
    of: int
    relay: int              # index in the relay list
    kind: int
    sloc: np.ndarray
    snorm: np.ndarray
    ss: np.ndarray
    spot_aim: np.ndarray    # the spotlight's aim, reflected (unused for other sources)


def relays(scene, tris, mat_of: dict, table: list, notices: list) -> list[Relay]:
    """markvirtuals: the top-level surfaces whose material (an illum's alternate, as vsmaterial) is a
    mirror; polygons only (getpleq): others are warned about as Radiance does."""
    from .compile import MAT_MIRROR
    face_k = {int(o): k for k, o in enumerate(tris.polygons)} if tris is not None and len(tris.polygons) else {}
    out = []
    for obj, mi in sorted(mat_of.items()):
        if table[mi][0] != MAT_MIRROR:  # (an illum whose alternate is a mirror is not a relay here)
            continue
        t = int(scene.otype[obj])
        if t != ot.OBJ_FACE:
            notices.append(f"{scene.describe(obj)}: secondary sources not supported")
            continue
        if obj not in face_k:
            continue                    # degenerate polygon: no triangles
        W = scene.reals(obj).reshape(-1, 3).astype(np.float64)
        n = np.asarray(tris.normal[face_k[obj]], np.float64)
        n = n / np.linalg.norm(n)
        offset = float(n @ W[0])
        c = W.mean(axis=0)              # fgetmaxdisk: the vertices' mean, onto the plane
        c = c + (offset - float(n @ c)) * n
        rad2 = float(((W - c) ** 2).sum(axis=1).max())
        out.append(Relay(obj, mi, n, offset, c, rad2))
    return out


def _reflect_dir(v, n):
    return v - 2.0 * float(v @ n) * n


def _reflect_point(p, n, offset):
    return p - 2.0 * (float(p @ n) - offset) * n


def virtual_sources(srcs, relay_list: list[Relay], dr: int, distant_kind: int, flat_kinds: set,
                    spot_aims: np.ndarray) -> list[Virtual]:
    """markvirtuals' virtual sources of ``srcs`` (compile.Sources) through ``relay_list``, to ``dr``
    relays.  ``spot_aims``: each real source's spotlight aim (zero for others)."""
    nreal = len(srcs.kind)
    if dr <= 0 or not relay_list or nreal == 0:
        return []
    out: list[Virtual] = []

    def src(i):
        """(kind, sloc, snorm, ss, srad, circ, maxrad, so, relay) of source i, real or virtual."""
        if i < nreal:
            return (int(srcs.kind[i]), srcs.sloc[i], srcs.snorm[i], srcs.ss[i], float(srcs.srad[i]),
                    int(srcs.circ[i]), float(srcs.maxrad[i]), int(srcs.obj[i]), -1)
        v = out[i - nreal]
        return (v.kind, v.sloc, v.snorm, v.ss, float(srcs.srad[_root(i)]), int(srcs.circ[_root(i)]),
                float(srcs.maxrad[_root(i)]), relay_list[v.relay].obj, v.relay)

    def _root(i):
        while i >= nreal:
            i = out[i - nreal].of
        return i

    def aim(i):
        return spot_aims[i] if i < nreal else out[i - nreal].spot_aim

    def mir_proj(r: Relay, i) -> bool:
        """m_mirror.c mir_proj: the source's extreme point toward the mirror is in front of it."""
        kind, sloc, snorm, ss, _, circ, _, _, _ = src(i)
        offs = 0.0 if kind == distant_kind else r.offset
        corr = 1.0
        if circ:
            corr = 1.12837917 if (kind in flat_kinds or kind == distant_kind) else 1.0 / 0.7236
        sc = np.array(sloc, np.float64)
        for k in ((SV, SU) if kind in flat_kinds else (SW, SV, SU)):
            sc = sc + ss[k] * corr if float(r.normal @ ss[k]) > offs else sc - ss[k] * corr
        return float(sc @ r.normal) > offs + FTINY

    def getdisk(r: Relay, i) -> float:
        """virtuals.c getdisk: the relay's disk, or 0 where the source's own relay hides it."""
        kind, sloc, _, _, _, _, _, _, rel = src(i)
        if rel < 0:
            return r.rad2
        prev = relay_list[rel]
        rd = float(prev.normal @ sloc)
        if kind != distant_kind:
            rd -= prev.offset
        d = float(prev.normal @ r.centre) - prev.offset
        if (d > 0.0) != (rd > 0.0):
            return r.rad2
        if d * d >= r.rad2:
            return 0.0
        rdoto = float(prev.normal @ r.normal)
        if d * d >= r.rad2 * (1.0 - rdoto * rdoto):
            return 0.0
        return r.rad2

    def makevsrc(ri: int, i) -> int:
        r = relay_list[ri]
        kind, sloc, snorm, ss, srad, _, maxrad, _, _ = src(i)
        if getdisk(r, i) <= FTINY:
            return -1
        if kind == distant_kind:
            if maxrad > 0.0:
                return -1                   # SPROX distant: never here
            nsloc = _reflect_dir(np.asarray(sloc, np.float64), r.normal)
            nsloc = nsloc / np.linalg.norm(nsloc)
        else:
            nsloc = _reflect_point(np.asarray(sloc, np.float64), r.normal, r.offset)
            d = float(np.linalg.norm(r.centre - nsloc))
            if d == 0.0:
                return -1                   # at the source
            if maxrad > 0.0 and d > maxrad:
                return -1                   # glow: too far away
        nss = np.array([_reflect_dir(np.asarray(ss[k], np.float64), r.normal) for k in range(3)])
        nsnorm = _reflect_dir(np.asarray(snorm, np.float64), r.normal)
        if kind in flat_kinds:
            nsnorm = nsnorm / np.linalg.norm(nsnorm)
        a = np.asarray(aim(i), np.float64)
        out.append(Virtual(i, ri, kind, nsloc, nsnorm, nss, _reflect_dir(a, r.normal)))
        return nreal + len(out) - 1

    def addvirtuals(i, nr):
        if nr <= 0:
            return
        for ri, r in enumerate(relay_list):          # vproject
            if r.obj == src(i)[7]:
                continue                    # objects cannot project themselves
            if mir_proj(r, i):
                ns = makevsrc(ri, i)
                if ns >= 0:
                    addvirtuals(ns, nr - 1)

    for i in range(nreal - 1, -1, -1):
        addvirtuals(i, dr)
    return out

"""Virtual light sources: the light sources seen in planar mirrors and through prisms, for -dr
(rt/virtuals.c markvirtuals, addvirtuals, vproject, makevsrc, getdisk; m_mirror.c's mir_proj and
mirrorproj; m_direct.c's dir_proj, materials/prism.py).

Each source in front of a relay polygon (a mirror, prism1 or prism2) gets a virtual copy, its geometry
through the relay's projection: a mirror's reflection through its plane; a prism's shear (and, where it
turns light back, reflection) that takes the direction to the polygon's centre to the direction the
prism's expressions redirect it to there, one for each of prism2's two redirections.  A copy may itself be
relayed by another relay, to -dr levels.  Direct lighting samples a virtual source as any other (its
partition, solid angle and coefficient from the projected geometry); its shadow ray must reach the relay
polygon it was made by, is reflected or redirected there (a mirror's colour and patterns; a prism's
coefficient and direction for that ray) and goes on to the source it was made from (direct.py's
``source_seen``).

Left out, as they only cull (Radiance's results without them are the same
up to its sampling): the spot cones makevsrc gives each virtual source toward
its relay (commonspot, checkspot) and vstestvis's pretest (-dp), which drops
a virtual source its samples find wholly blocked and skips the shadow test of
one they find wholly visible; every shadow ray is traced here.  A relay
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
    """A mirror or prism polygon that can relay light (a virtual source object)."""
    obj: int                # its object
    mat: int                # its material row
    kind: int               # and that row's kind (MAT_MIRROR, MAT_PRISM1, MAT_PRISM2)
    normal: np.ndarray      # getplaneq: the plane's unit normal and offset (normal . x = offset)
    offset: float
    centre: np.ndarray      # getmaxdisk: centre and squared radius of its disk
    rad2: float


@dataclass
class Virtual:
    """One virtual source: the projected geometry of source ``of`` (a real source's index, or
    nreal + a virtual's index), made by ``relay``'s projection ``pn`` (sa.sv.pn: 0, or 1 for prism2's second)."""
    of: int
    relay: int              # index in the relay list
    kind: int
    sloc: np.ndarray
    snorm: np.ndarray
    ss: np.ndarray
    spot_aim: np.ndarray    # the spotlight's aim, projected (unused for other sources)
    pn: int = 0


def relays(scene, tris, mat_of: dict, table: list, notices: list) -> list[Relay]:
    """markvirtuals: the top-level surfaces whose material (an illum's alternate, as vsmaterial) is a
    mirror, prism1 or prism2; polygons only (getpleq): others are warned about as Radiance does."""
    from .compile import RELAYS
    face_k = {int(o): k for k, o in enumerate(tris.polygons)} if tris is not None and len(tris.polygons) else {}
    out = []
    for obj, mi in sorted(mat_of.items()):
        if table[mi][0] not in RELAYS:  # (an illum whose alternate is a relay is not a relay here)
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
        out.append(Relay(obj, mi, int(table[mi][0]), n, offset, c, rad2))
    return out


def mirror_projection(n: np.ndarray, offset: float) -> np.ndarray:
    """m_mirror.c mirrorproj: the reflection through the plane n . x = offset, as Radiance's MAT4 (row
    vectors: a point p goes to p pm[:3, :3] + pm[3, :3])."""
    pm = np.eye(4)
    pm[:3, :3] -= 2.0 * np.outer(n, n)
    pm[3, :3] = 2.0 * offset * n
    return pm


def _dir(v, pm):
    return np.asarray(v, np.float64) @ pm[:3, :3]           # multv3


def _point(p, pm):
    return np.asarray(p, np.float64) @ pm[:3, :3] + pm[3, :3]    # multp3


def virtual_sources(srcs, relay_list: list[Relay], dr: int, distant_kind: int, flat_kinds: set,
                    spot_aims: np.ndarray, project=None) -> list[Virtual]:
    """markvirtuals' virtual sources of ``srcs`` (compile.Sources) through ``relay_list``, to ``dr``
    relays.  ``spot_aims``: each real source's spotlight aim (zero for others); ``project(relay, pn, sloc,
    distant)``: a prism's projection pn of a source at sloc (a direction if distant), Radiance's MAT4 or None
    (materials/prism.py dir_proj; needed where a relay is a prism)."""
    from .compile import MAT_MIRROR, MAT_PRISM1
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

    def projections(r: Relay, i):
        """vproject: relay r's projections of source i, as (MAT4, pn)."""
        if r.kind == MAT_MIRROR:
            if mir_proj(r, i):
                yield mirror_projection(r.normal, r.offset), 0
            return
        kind, sloc = src(i)[:2]
        for pn in range(1 if r.kind == MAT_PRISM1 else 2):
            pm = project(r, pn, np.asarray(sloc, np.float64), kind == distant_kind)
            if pm is not None:
                yield pm, pn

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

    def makevsrc(ri: int, i, pm: np.ndarray, pn: int) -> int:
        r = relay_list[ri]
        kind, sloc, snorm, ss, srad, _, maxrad, _, _ = src(i)
        if np.allclose(pm, np.eye(4), rtol=0.0, atol=1e-6):
            return -1                       # a no-op (makevsrc's isident4; Radiance then returns source 0)
        if getdisk(r, i) <= FTINY:
            return -1
        if kind == distant_kind:
            if maxrad > 0.0:
                return -1                   # SPROX distant: never here
            nsloc = _dir(sloc, pm)
            nsloc = nsloc / np.linalg.norm(nsloc)
        else:
            nsloc = _point(sloc, pm)
            d = float(np.linalg.norm(r.centre - nsloc))
            if d == 0.0:
                return -1                   # at the source
            if maxrad > 0.0 and d > maxrad:
                return -1                   # glow: too far away
        nss = np.array([_dir(ss[k], pm) for k in range(3)])
        nsnorm = _dir(snorm, pm)
        if kind in flat_kinds:
            nsnorm = nsnorm / np.linalg.norm(nsnorm)
        a = _dir(aim(i), pm)
        if r.kind != MAT_MIRROR and np.linalg.norm(a) > 0.0:
            a = a / np.linalg.norm(a)       # (a shear changes its length)
        out.append(Virtual(i, ri, kind, nsloc, nsnorm, nss, a, pn))
        return nreal + len(out) - 1

    def addvirtuals(i, nr):
        if nr <= 0:
            return
        for ri, r in enumerate(relay_list):          # vproject
            if r.obj == src(i)[7]:
                continue                    # objects cannot project themselves
            for pm, pn in projections(r, i):
                ns = makevsrc(ri, i, pm, pn)
                if ns >= 0:
                    addvirtuals(ns, nr - 1)

    for i in range(nreal - 1, -1, -1):
        addvirtuals(i, dr)
    return out

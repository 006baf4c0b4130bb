"""Small light sources drawn into the picture, as Radiance's rt/srcdraw.c.

rpict samples pixels sparsely (-ps), so a source narrower than the sample
spacing could be missed; it therefore projects every such source into the
image afterwards and, for each pixel it covers, traces one shadow ray at the
centre of the covered part and blends the source in by the covered area:
``w L + (1 - w) pixel``.  This also makes thin sources (fluorescent tubes,
distant small lamps) cover pixels by their area, not by whether a pixel
centre happens to hit them, which is what luminance and glare analysis
read.  rpict-gpu traces every pixel but keeps rpict's -ps for this test, so
the picture is rpict's.

The polygon work (projection, clipping, areas) is small and on the host;
the shadow rays run in one kernel launch.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from radparse.view import VL_GOOD, View, viewloc

from .camera import ViewGPU, viewray
from .compile import MAT_MIST, MAT_PRISM1, MAT_PRISM2, MAT_SPOT, SRC_DISTANT, SRC_FLAT, SceneGPU
from .materials.antimatter import shadow_antimatter
from .medium import NO_MEDIUM, ShadowMedium, extinction_factor, mist_crossing, shadow_medium_at
from .trace import FHUGE, cone_solid_angle, distant_hit

FTINY = 1e-6
MAXVERT = 10
# srcdraw.c sourcepoly: corner orders for the projected box of a volume source
_CUBEORD = ((1, 3, 2, 6, 4, 5), (0, 4, 5, 7, 3, 2), (0, 1, 3, 7, 6, 4), (0, 1, 5, 7, 6, 2),
            (0, 2, 6, 7, 5, 1), (0, 4, 6, 7, 3, 1), (0, 2, 3, 7, 5, 4), (1, 5, 4, 6, 2, 3))


def _hp_clip(vl, cv: float, crit: str):
    """hp_clip_poly: keep the part of polygon ``vl`` in one half-plane."""
    def inside(p):
        return {"above": p[1] < cv, "below": p[1] >= cv, "right": p[0] < cv, "left": p[0] >= cv}[crit]

    def cross(a, b):
        if crit in ("above", "below"):
            return (a[0] + (cv - a[1]) / (b[1] - a[1]) * (b[0] - a[0]), cv)
        return (cv, a[1] + (cv - a[0]) / (b[0] - a[0]) * (b[1] - a[1]))

    out = []
    if not vl:
        return out
    s = vl[-1]
    for p in vl:
        if inside(p):
            if not inside(s):
                out.append(cross(s, p))
            out.append(p)
        elif inside(s):
            out.append(cross(s, p))
        s = p
    return out


def box_clip(vl, xl, xr, yb, ya):
    """box_clip_poly."""
    v = _hp_clip(vl, yb, "below")
    v = _hp_clip(v, ya, "above")
    v = _hp_clip(v, xl, "left")
    return _hp_clip(v, xr, "right")


def poly_area(vl) -> float:
    if len(vl) < 3:
        return 0.0
    a = 0.0
    v0 = (vl[1][0] - vl[0][0], vl[1][1] - vl[0][1])
    for i in range(2, len(vl)):
        v1 = (vl[i][0] - vl[0][0], vl[i][1] - vl[0][1])
        a += v0[0] * v1[1] - v0[1] * v1[0]
        v0 = v1
    return a * (0.5 if a >= 0.0 else -0.5)


def convex_hull(vl):
    """srcdraw.c convex_hull: drop vertices while the area does not shrink."""
    vlo = list(vl)
    voa = poly_area(vlo)
    i = 0
    while i < len(vlo):
        vlt = vlo[:i] + vlo[i + 1:]
        vta = poly_area(vlt)
        if vta >= voa:
            voa = vta
            vlo = vlt
            continue
        i += 1
    return vlo


def minw2(vl, ar2: float) -> float:
    w2min = 1e10
    nv = len(vl)
    p0 = vl[-1]
    for i in range(nv):
        p1 = vl[i]
        d2 = (p1[0] - p0[0]) ** 2 + (p1[1] - p0[1]) ** 2 * ar2
        w2max = 0.0
        for j in range(1, nv - 1):
            p2 = vl[(i + j) % nv]
            w2 = (p1[0] - p0[0]) * (p2[1] - p0[1]) - (p1[1] - p0[1]) * (p2[0] - p0[0])
            w2 = w2 * w2 * ar2 / d2 if d2 > 0 else 0.0
            w2max = max(w2max, w2)
        w2min = min(w2min, w2max)
        p0 = p1
    return w2min


def sourcepoly(view: View, kind: int, sloc, snorm, ss, srad: float):
    """The source's outline in the image, or None (srcdraw.c sourcepoly)."""
    if kind in (SRC_FLAT, SRC_DISTANT):
        if kind == SRC_DISTANT:
            if view.type == "l" or srad >= 0.05:
                return None
        else:
            if np.dot(sloc - view.vp, snorm) >= 0.0:
                return None          # faces away
        pts = []
        for j in range(4):
            ap = sloc + (ss[0] if j in (1, 2) else -ss[0]) + (ss[1] if j in (2, 3) else -ss[1])
            if kind == SRC_DISTANT:
                ap = ap * (1.0 + view.vfore) + view.vp
            ip, fl = viewloc(view, ap)
            if fl != VL_GOOD:
                return None
            pts.append((ip[0], ip[1]))
        return pts
    ap = sloc - view.vp
    d = int(np.dot(ap, ss[0]) > 0) | int(np.dot(ap, ss[1]) > 0) << 1 | int(np.dot(ap, ss[2]) > 0) << 2
    pts = []
    for c in _CUBEORD[d]:
        p = sloc + (ss[0] if c & 1 else -ss[0]) + (ss[1] if c & 2 else -ss[1]) + (ss[2] if c & 4 else -ss[2])
        ip, fl = viewloc(view, p)
        if fl != VL_GOOD:
            return None
        pts.append((ip[0], ip[1]))
    return convex_hull(pts)


def small_sources(view: View, sources, hres: int, psample: int, illum=None) -> list:
    """init_drawsources: (source index, image polygon) of every source
    narrower than ``psample`` pixels (illum sources excepted)."""
    out = []
    for i in range(len(sources.kind)):     # sphead's order: source 0 first
        if illum is not None and illum[i]:
            continue                           # illums are not drawn
        poly = sourcepoly(view, int(sources.kind[i]), sources.sloc[i], sources.snorm[i], sources.ss[i],
                          float(sources.srad[i]))
        if poly is None:
            continue
        poly = box_clip(poly, 0.0, 1.0, 0.0, 1.0)
        if len(poly) < 3:
            continue
        if minw2(poly, view.vn2 / view.hn2) > psample * psample / (hres * hres):
            continue
        out.append((i, poly))
    return out


def make_shadow_kernel(intersect, has_distant: bool, transmit, material_pattern, has_patterns: bool,
                       has_virtual: bool = False, has_mirror_patterns: bool = False, has_clip: bool = False,
                       has_mist: bool = False, redirect=None):
    """``material_pattern``: the scene's patterns, applied to the sources' colours where ``has_patterns``
    (some light source has patterns: rayvalue's shadow ray shades the source with them); ``has_virtual``:
    virtual sources, whose rays are relayed by their mirrors (m_mirror, with its patterns where
    ``has_mirror_patterns``) toward the sources they relay; ``has_clip``: antimatter (materials/antimatter.py);
    ``has_mist``: mist volumes, whose boundaries change what the rays are absorbed by (medium.mist_crossing);
    ``redirect`` (patterns.apply make_redirect_func): where some virtual source is relayed by a prism, which
    redirects its rays (m_direct, materials/prism.py)."""
    has_prism = redirect is not None
    prism_relay = None
    if has_prism:
        from .materials.prism import make_prism_relay
        prism_relay = make_prism_relay(redirect)
    @wp.kernel(enable_backward=False, module="unique")
    def source_rays(scene: SceneGPU, view: ViewGPU, cx: wp.array(dtype=float), cy: wp.array(dtype=float),
                    src: wp.array(dtype=wp.int32), bv: int, smed: ShadowMedium, out: wp.array(dtype=wp.vec3)):
        """One SHADOW ray per covered pixel, aimed at its source (rayvalue), absorbed by the medium it crosses
        (``smed``, the global one at the eye: -me x (1 - -ma), rayparticipate; mist boundaries change it)."""
        k = wp.tid()
        r = viewray(view, cx[k], cy[k])
        out[k] = wp.vec3(0.0)
        if r.rmax < -FTINY:
            return
        s = src[k]
        o = r.org
        d = r.dir
        tr = wp.vec3(1.0)
        tmax = FHUGE
        if r.rmax > 0.0:
            tmax = r.rmax
        clip = int(0)
        inside = int(0)
        med = smed
        for _ in range(24):
            h = intersect(scene, o, d, scene.eps, tmax)
            if wp.max(med.cext) > NO_MEDIUM:
                rot = FHUGE
                if h.hit != 0:
                    rot = h.t
                tr = wp.cw_mul(tr, extinction_factor(med.cext, rot))
            if h.hit == 0:
                if wp.static(has_distant):
                    if scene.src_kind[s] == SRC_DISTANT and tmax >= FHUGE and scene.src_next[s] < 0:
                        i = distant_hit(scene, d)
                        if i >= 0 and scene.dsrc_obj[i] == scene.src_obj[s]:
                            c = scene.src_color[s]
                            if wp.static(has_patterns):
                                c = wp.cw_mul(c, material_pattern(scene, scene.src_mat[s], -1, d, -d, o,
                                                                  FHUGE, 1.0))
                            out[k] = wp.cw_mul(tr, c)
                return
            if h.obj == scene.src_obj[s]:
                if wp.static(has_prism):
                    if scene.src_next[s] >= 0:
                        m = scene.src_relay_mat[s]
                        if scene.mat_kind[m] == MAT_PRISM1 or scene.mat_kind[m] == MAT_PRISM2:
                            rv = prism_relay(scene, s, o + d * h.t, d, h.normal, h.t)   # redirected there
                            ndir = wp.vec3(rv[1], rv[2], rv[3])
                            if rv[0] <= 0.0 or wp.length_sq(ndir) <= 0.0:
                                return
                            tr = tr * rv[0]
                            o = o + d * h.t
                            d = wp.normalize(ndir)
                            tmax = FHUGE
                            s = scene.src_next[s]
                            continue
                if wp.dot(d, h.normal) >= 0.0:
                    return                                   # the back of the source or mirror
                if wp.static(has_virtual):
                    if scene.src_next[s] >= 0:              # the mirror of a virtual source: relayed
                        rod = -wp.dot(d, h.normal)
                        m = scene.src_relay_mat[s]
                        mc = scene.mat_color[m]
                        if wp.static(has_mirror_patterns):
                            mc = wp.cw_mul(mc, material_pattern(scene, m, -1, d, h.normal, o + d * h.t, h.t, rod))
                        tr = wp.cw_mul(tr, mc)
                        o = o + d * h.t
                        d = wp.normalize(d + h.normal * (2.0 * rod))
                        tmax = FHUGE
                        s = scene.src_next[s]
                        continue
                c = scene.src_color[s]                   # the front of the source
                if wp.static(has_patterns):
                    c = wp.cw_mul(c, material_pattern(scene, scene.src_mat[s], -1, d, h.normal, o + d * h.t,
                                                      h.t, -wp.dot(d, h.normal)))
                out[k] = wp.cw_mul(tr, c)
                sm = scene.src_mat[s]
                if scene.mat_kind[sm] == MAT_SPOT:  # outside the spot
                    if scene.mat_spot[sm][3] < cone_solid_angle(scene.src_aim[s], -d):
                        out[k] = wp.vec3(0.0)
                return
            if wp.static(has_clip):
                if h.mat >= 0:
                    ac = shadow_antimatter(scene, h.mat, -wp.dot(d, h.normal), clip, inside)
                    clip = ac[0]
                    inside = ac[1]
                    if ac[2] == 0:
                        o = o + d * h.t                  # a clipped surface or antimatter: passed
                        tmax = tmax - h.t
                        continue
                    if ac[2] == 2:
                        return                           # the cut's face: opaque here
            if wp.static(has_mist):
                if h.mat >= 0 and scene.mat_kind[h.mat] == MAT_MIST:
                    med, fix = mist_crossing(scene, h.mat, int(wp.dot(d, h.normal) < 0.0), h.t, med)
                    tr = wp.cw_mul(tr, fix)
                    o = o + d * h.t
                    tmax = tmax - h.t
                    continue
            f = transmit(scene, h, o, d, bv)
            if f[3] == 0.0:
                return                                   # blocked
            tr = wp.cw_mul(tr, wp.vec3(f[0], f[1], f[2]))
            o = o + d * h.t
            tmax = tmax - h.t
    return source_rays


def _bigdiff(c1, c2, md: float) -> bool:
    return bool(np.any((c1 - c2 > md * c2) | (c2 - c1 > md * c1)))


def draw_sources(pixels: np.ndarray, depth: np.ndarray | None, compiled, view: View, view_gpu, psample: int,
                 device, kernel, bv: bool = True, medium=((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))) -> int:
    """drawsources over the whole picture (rows top to bottom); returns the
    number of pixels changed.  ``medium``: the global medium's -me and -ma, where the rays start."""
    vres, hres = pixels.shape[:2]
    todo = []               # (row, col, w, source, cx, cy)
    from .compile import MAT_ILLUM
    illum = [compiled.material_kinds[m] == MAT_ILLUM for m in compiled.sources.mat]
    listed = small_sources(view, compiled.sources, hres, psample, illum)
    if compiled.virtual_sources is not None:             # and the virtual ones (all sources, as Radiance)
        nreal = len(compiled.sources.kind)
        illum = [compiled.material_kinds[m] == MAT_ILLUM for m in compiled.virtual_sources.mat]
        listed += [(nreal + i, poly) for i, poly in small_sources(view, compiled.virtual_sources, hres, psample,
                                                                  illum)]
    for sn, poly in listed:
        xs = [p[0] for p in poly]
        ys = [p[1] for p in poly]
        xmin = max(0, int(min(xs) * hres + FTINY))
        xmax = min(hres - 1, int(max(xs) * hres - FTINY))
        ymin = max(0, int(min(ys) * vres + FTINY))
        ymax = min(vres - 1, int(max(ys) * vres - FTINY))
        for y in range(ymin, ymax + 1):
            for x in range(xmin, xmax + 1):
                pp = box_clip(poly, x / hres, (x + 1.0) / hres, y / vres, (y + 1.0) / vres)
                if len(pp) < 3:
                    continue
                cxy = np.mean(np.asarray(pp), axis=0)
                todo.append((vres - 1 - y, x, poly_area(pp) * hres * vres, sn, cxy[0], cxy[1]))
    if not todo:
        return 0
    cols = list(zip(*todo))
    n = len(todo)
    cx = wp.array(np.array(cols[4], np.float32), dtype=float, device=device)
    cy = wp.array(np.array(cols[5], np.float32), dtype=float, device=device)
    src = wp.array(np.array(cols[3], np.int32), dtype=wp.int32, device=device)
    out = wp.zeros(n, dtype=wp.vec3, device=device)
    wp.launch(kernel, dim=n, inputs=[compiled.gpu, view_gpu, cx, cy, src, int(bv), shadow_medium_at(*medium), out],
              device=device)
    vals = out.numpy()
    changed = 0
    for (row, x, w, sn, _, _), L in zip(todo, vals):
        if L.max() <= FTINY:
            continue                      # missed or blocked
        pix = pixels[row, x]
        if not _bigdiff(L, pix, 0.01):
            pixels[row, x] = pix * w
        else:
            pixels[row, x] = L * w + pix * (1.0 - w)
        changed += 1
    return changed

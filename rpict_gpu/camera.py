"""Primary rays on the device: Radiance's viewray (common/image.c) as a wp.func.

The view's derived vectors come from radparse.view.setview on the host;
here they travel in a :class:`ViewGPU` struct.  Returns rmax like viewray:
-1 where the image point is outside the view, 0 for no aft limit.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from radparse.view import View, setview

VIEW_TYPES = {"v": 0, "l": 1, "c": 2, "h": 3, "a": 4, "s": 5}
PI = 3.14159265358979323846
FTINY = 1e-6


@wp.struct
class ViewGPU:
    vtype: int
    vp: wp.vec3
    vdir: wp.vec3
    hvec: wp.vec3
    vvec: wp.vec3
    hn2: float
    vn2: float
    horiz: float
    vert: float
    hoff: float
    voff: float
    vfore: float
    vaft: float
    vdist: float


def view_to_gpu(view: View, origin=None) -> ViewGPU:
    """The view on the device, its point in the scene's device frame (``origin``: CompiledScene.origin)."""
    setview(view)
    g = ViewGPU()
    g.vtype = VIEW_TYPES[view.type]
    vp = np.asarray(view.vp, dtype=np.float64)
    g.vp = wp.vec3(*(vp if origin is None else vp - np.asarray(origin, np.float64)))
    g.vdir = wp.vec3(*np.asarray(view.vdir, dtype=np.float64))
    g.hvec = wp.vec3(*np.asarray(view.hvec, dtype=np.float64))
    g.vvec = wp.vec3(*np.asarray(view.vvec, dtype=np.float64))
    g.hn2 = float(view.hn2)
    g.vn2 = float(view.vn2)
    g.horiz = float(view.horiz)
    g.vert = float(view.vert)
    g.hoff = float(view.hoff)
    g.voff = float(view.voff)
    g.vfore = float(view.vfore)
    g.vaft = float(view.vaft)
    g.vdist = float(view.vdist)
    return g


@wp.struct
class Ray:
    org: wp.vec3
    dir: wp.vec3
    rmax: float   # -1 outside the view, 0 no limit


@wp.func
def viewray(v: ViewGPU, x_in: float, y_in: float) -> Ray:
    """image.c viewray: x, y in [0,1], y = 0 at the bottom."""
    x = x_in + v.hoff - 0.5
    y = y_in + v.voff - 0.5
    r = Ray()
    r.rmax = 0.0
    if v.vtype == 1:                                  # parallel
        r.org = v.vp + v.vfore * v.vdir + x * v.hvec + y * v.vvec
        r.dir = v.vdir
        if v.vaft > FTINY:
            r.rmax = v.vaft - v.vfore
        return r
    if v.vtype == 0:                                  # perspective
        d = v.vdir + x * v.hvec + y * v.vvec
        r.org = v.vp + v.vfore * d
        dl = wp.length(d)
        r.dir = d / dl
        if v.vaft > FTINY:
            r.rmax = (v.vaft - v.vfore) * dl
        return r
    d = wp.vec3(0.0)
    if v.vtype == 3:                                  # hemispherical fisheye
        z = 1.0 - x * x * v.hn2 - y * y * v.vn2
        if z < 0.0:
            r.rmax = -1.0
            return r
        d = wp.sqrt(z) * v.vdir + x * v.hvec + y * v.vvec
    elif v.vtype == 2:                                # cylindrical panorama
        theta = x * v.horiz * (PI / 180.0)
        d = wp.cos(theta) * v.vdir + wp.sin(theta) * v.hvec + y * v.vvec
    elif v.vtype == 4:                                # angular fisheye
        x2 = x * v.horiz / 180.0
        y2 = y * v.vert / 180.0
        rr = x2 * x2 + y2 * y2
        if rr > 1.0:
            r.rmax = -1.0
            return r
        rr = wp.sqrt(rr)
        z = wp.cos(PI * rr)
        s = PI
        if rr > FTINY:
            s = wp.sqrt(1.0 - z * z) / rr
        d = z * v.vdir + s * x2 * v.hvec + s * y2 * v.vvec
    else:                                             # planisphere
        x2 = x * wp.sqrt(v.hn2)
        y2 = y * wp.sqrt(v.vn2)
        dd = x2 * x2 + y2 * y2
        z = (1.0 - dd) / (1.0 + dd)
        d = z * v.vdir + (1.0 + z) * x2 * v.hvec + (1.0 + z) * y2 * v.vvec
    r.org = v.vp + v.vfore * d
    dl = wp.length(d)
    r.dir = d / dl
    if v.vaft > FTINY:
        r.rmax = v.vaft - v.vfore
        if v.vtype == 2:
            r.rmax = r.rmax * dl
    return r


@wp.func
def square2disk(seedx: float, seedy: float) -> wp.vec2:
    """disk2square.c square2disk: Shirley's concentric map to the unit disk."""
    a = 2.0 * seedx - 1.0
    b = 2.0 * seedy - 1.0
    r = float(0.0)
    phi = float(0.0)
    if a > -b:
        if a > b:
            r = a
            phi = (PI / 4.0) * (b / a)
        else:
            r = b
            phi = (PI / 4.0) * (2.0 - (a / b))
    else:
        if a < b:
            r = -a
            phi = (PI / 4.0) * (4.0 + (b / a))
        else:
            r = -b
            if b != 0.0:
                phi = (PI / 4.0) * (6.0 - (a / b))
    return wp.vec2(r * wp.cos(phi), r * wp.sin(phi))


@wp.func
def jitteraperture(v: ViewGPU, r: Ray, dia: float, u1: float, u2: float, u3: float) -> Ray:
    """jitteraperture.c: the ray from a random point of the aperture (diameter -pd) about the view point, aimed
    at where viewray's ray meets the focal distance vdist (perspective and parallel views; the others also
    moved along vdir by up to pi/8 -pd), then moved forward to the fore clipping plane.  As Radiance's, a
    parallel view's ray starts about the view point itself (viewray's offset over the view plane is not
    kept: every ray of such a view goes through the point vdist ahead).  rmax 0 where the direction is null
    (rpict: a black pixel)."""
    out = r
    df = square2disk(u1, u2) * (0.5 * dia)
    org = wp.vec3(0.0)
    d = wp.vec3(0.0)
    if v.vtype == 0 or v.vtype == 1:
        adj = float(1.0)
        if v.vtype == 0:
            adj = adj / wp.dot(r.dir, v.vdir)
        org = v.vp + (df[0] / wp.sqrt(v.hn2)) * v.hvec + (df[1] / wp.sqrt(v.vn2)) * v.vvec
        d = v.vp + adj * v.vdist * r.dir - org
    else:
        shift = PI / 4.0 * dia * (0.5 - u3)
        dx = df[0]
        dy = df[1]
        if v.vtype != 4 and v.vtype != 5:             # not angular fisheye or planisphere
            if v.vtype != 2:                          # nor cylindrical panorama
                dx = dx / wp.sqrt(v.hn2)
            dy = dy / wp.sqrt(v.vn2)
        org = v.vp + dx * v.hvec + dy * v.vvec + shift * v.vdir
        d = v.vp + v.vdist * r.dir - org
    dl = wp.length(d)
    if dl == 0.0:
        out.rmax = -1.0
        return out
    d = d / dl
    fore = v.vfore
    if fore > FTINY:
        if v.vtype == 0:
            fore = fore / wp.dot(d, v.vdir)
        org = org + d * fore
    out.org = org
    out.dir = d
    return out

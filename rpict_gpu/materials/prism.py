"""prism1 and prism2: light-redirecting materials (rt/m_direct.c).

A prism surface is not shaded: a ray that hits it goes on as one TRANS ray
(prism1) or two (prism2), each with the coefficient and in the direction its
expressions give for that ray (``coef1 dx1 dy1 dz1``, and ``coef2 dx2 dy2 dz2``
for prism2's second), in function space through the material's transform.
Light sources reach through it only as virtual sources (virtuals.py): a
shadow ray toward one of a prism's virtual sources is redirected at the
prism toward the source it relays, its expressions told that source's
direction (DxA DyA DzA); a shadow ray toward any other source is blocked.

Where each part is:
- the expressions' two rows per redirection, and DxA..: patterns/table.py
  PRISM1, PRISM2; patterns/apply.py ``redirect`` evaluates them;
- a ray that hits a prism: render.py (the prism branch of trace_path);
- a shadow ray relayed by a prism: ``make_prism_relay`` here, for direct.py ``source_seen`` and srcdraw.py;
- the virtual sources' geometry: here, ``prism_projector`` (dir_proj), for
  virtuals.py's makevsrc.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from ..compile import SceneGPU

FTINY = 1e-6

_kernels: dict = {}


def _projection_kernel(redirect):
    """A kernel evaluating ``redirect`` for one query per thread (a prism row and the ray at its hit)."""
    got = _kernels.get(id(redirect))
    if got is not None and got[0] is redirect:
        return got[1]

    @wp.kernel(enable_backward=False, module="unique")
    def prism_redirections(scene: SceneGPU, row: wp.array(dtype=wp.int32), d: wp.array(dtype=wp.vec3),
                           n: wp.array(dtype=wp.vec3), p: wp.array(dtype=wp.vec3), t: wp.array(dtype=float),
                           out: wp.array(dtype=wp.vec4)):
        k = wp.tid()
        out[k] = redirect(scene, row[k], -1, wp.vec2(0.0), d[k], n[k], p[k], t[k], -wp.dot(d[k], n[k]), wp.vec3(0.0))

    _kernels[id(redirect)] = (redirect, prism_redirections)
    return prism_redirections


def make_prism_relay(redirect):
    """``prism_relay(scene, s, p, d, n, t)``: m_direct's redirection of a shadow ray toward virtual source s at
    its prism (hit at p, normal n, distance t, direction d): (coefficient, new direction, not normalized), its
    expressions told the direction from p to the source s relays (DxA DyA DzA)."""
    from ..compile import SRC_DISTANT

    @wp.func
    def prism_relay(scene: SceneGPU, s: int, p: wp.vec3, d: wp.vec3, n: wp.vec3, t: float) -> wp.vec4:
        nxt = scene.src_next[s]
        ldir = scene.src_loc[nxt]
        if scene.src_kind[nxt] != SRC_DISTANT:
            ldir = wp.normalize(scene.src_loc[nxt] - p)
        m = scene.src_relay_mat[s]
        return redirect(scene, scene.mat_funcrow[m] + 2 * scene.src_pn[s], -1, wp.vec2(0.0), d, n, p, t, -wp.dot(d, n),
                        ldir)

    return prism_relay


def _inside(pt: np.ndarray, tri: np.ndarray) -> bool:
    """Whether pt (on the triangle's plane) is inside the triangle (3 x 3), edges included."""
    a, b, c = tri
    n = np.cross(b - a, c - a)
    return all(float(np.cross(q - p, pt - p) @ n) >= -FTINY * float(n @ n)
               for p, q in ((a, b), (b, c), (c, a)))


def prism_projector(g, tris, features, origin, device):
    """m_direct.c dir_proj for virtuals.virtual_sources: ``project(relay, pn, sloc, distant)`` is the MAT4 of
    prism relay's projection pn of a source at sloc (a direction for a distant source), or None where it makes
    none.  A test ray from the source to the centre of the relay's disk must hit the polygon; the prism's
    expressions there (DxA.. 0) give the coefficient, which must be above FTINY, and the new direction; the
    projection shears the old direction into the new one, mirrored where it crosses the plane.  ``g``: the
    scene on ``device`` with its patterns (SceneGPU), whose expressions are evaluated there."""
    from ..patterns.apply import make_redirect_func
    from ..patterns.table import program_for
    redirect = make_redirect_func(program_for(features), "pattern_mix" in features, "pattern_instances" in features,
                                  "pattern_text" in features)
    kernel = _projection_kernel(redirect)
    funcrow = g.mat_funcrow.numpy()             # (read once: one projection per source, relay and redirection)
    faces: dict = {}                            # each relay's triangles

    def evaluate(row: int, d, n, p, t: float) -> np.ndarray:
        arr = lambda a, dt: wp.array(np.asarray(a, np.float32).reshape(1, -1) if dt is wp.vec3 else  # noqa: E731
                                     np.asarray([a]), dtype=dt, device=device)
        out = wp.zeros(1, dtype=wp.vec4, device=device)
        wp.launch(kernel, dim=1, inputs=[g, arr(row, wp.int32), arr(d, wp.vec3), arr(n, wp.vec3),
                                         arr(np.asarray(p) - origin, wp.vec3), arr(t, float), out], device=device)
        return out.numpy()[0].astype(np.float64)

    def project(relay, pn: int, sloc: np.ndarray, distant: bool):
        cent = relay.centre
        if distant:
            rdir = -sloc
            rorg = cent - rdir
        else:
            rdir = cent - sloc
            rorg = sloc
            if np.linalg.norm(rdir) == 0.0:
                return None                 # at the source
            rdir = rdir / np.linalg.norm(rdir)
        nv, od = relay.normal, relay.offset
        olddot = float(rdir @ nv)
        if abs(olddot) <= FTINY:
            return None                     # the old direction parallels the plane
        t = (od - float(nv @ rorg)) / olddot
        hit = rorg + t * rdir
        if relay.obj not in faces:
            faces[relay.obj] = tris.indices[tris.obj == relay.obj]
        if t <= 0.0 or not any(_inside(hit, tris.vertices[f]) for f in faces[relay.obj]):
            return None                     # no intersection
        v = evaluate(int(funcrow[relay.mat]) + 2 * pn, rdir, nv, hit, t)
        if v[0] <= FTINY:
            return None                     # insignificant
        newdir = v[1:]
        newdot = float(newdir @ nv)
        if abs(newdot) <= FTINY:
            return None                     # the new direction parallels the plane
        h = newdir / newdot - rdir / olddot
        pm = np.eye(4)
        pm[:3, :3] += np.outer(nv, h)
        pm[3, :3] = -od * h
        if (newdot > 0.0) != (olddot > 0.0):    # add mirroring
            pm[:3, :3] -= 2.0 * np.outer(nv, nv)
            pm[3, :3] += 2.0 * od * nv
        return pm

    return project

"""Warp's own ray-casting ceiling on a compiled scene's triangle mesh.

Coherent: the view's primary rays, first hit only (mesh_query_ray).
Incoherent: from each primary hit, 4 bounces in cosine-distributed random
directions, as the developers' guide measured (1.35 G and 0.51 G rays/s on
an H100 for a 276k-triangle room)."""

from __future__ import annotations

import time

import warp as wp

from rpict_gpu.camera import ViewGPU, viewray


@wp.kernel(enable_backward=False)
def _coherent(mesh: wp.uint64, view: ViewGPU, w: int, h: int, reps: int, hits: wp.array(dtype=wp.int32)):
    tid = wp.tid()
    pix = tid % (w * h)
    x = (float(pix % w) + 0.5) / float(w)
    y = (float(pix // w) + 0.5) / float(h)
    r = viewray(view, x, y)
    q = wp.mesh_query_ray(mesh, r.org, r.dir, 1.0e10)
    if q.result:
        hits[pix] = 1


@wp.kernel(enable_backward=False)
def _incoherent(mesh: wp.uint64, view: ViewGPU, w: int, h: int, hits: wp.array(dtype=wp.int32)):
    tid = wp.tid()
    x = (float(tid % w) + 0.5) / float(w)
    y = (float(tid // w) + 0.5) / float(h)
    r = viewray(view, x, y)
    o = r.org
    d = r.dir
    rng = wp.rand_init(1234, tid)
    n = int(0)
    for b in range(5):
        q = wp.mesh_query_ray(mesh, o, d, 1.0e10)
        if not q.result:
            break
        n += 1
        nn = wp.normalize(q.normal)
        if wp.dot(nn, d) > 0.0:
            nn = -nn
        o = o + d * q.t + nn * 1.0e-4
        # cosine direction about nn
        u = wp.normalize(wp.cross(nn, wp.vec3(0.3, 0.5, 0.8)))
        v = wp.cross(nn, u)
        r1 = wp.randf(rng)
        r2 = wp.randf(rng)
        s = wp.sqrt(r1)
        phi = 6.283185307 * r2
        d = wp.normalize(u * (s * wp.cos(phi)) + v * (s * wp.sin(phi)) + nn * wp.sqrt(1.0 - r1))
    hits[tid] = n


def measure_ceiling(compiled, view_gpu, w: int, h: int, device) -> dict:
    mesh = compiled.gpu.mesh
    reps = 8
    hits = wp.zeros(w * h, dtype=wp.int32, device=device)
    wp.launch(_coherent, dim=w * h, inputs=[mesh, view_gpu, w, h, 1, hits], device=device)
    wp.synchronize_device(device)
    t = time.perf_counter()
    wp.launch(_coherent, dim=w * h * reps, inputs=[mesh, view_gpu, w, h, reps, hits], device=device)
    wp.synchronize_device(device)
    coh = w * h * reps / (time.perf_counter() - t)
    wp.launch(_incoherent, dim=w * h, inputs=[mesh, view_gpu, w, h, hits], device=device)
    wp.synchronize_device(device)
    t = time.perf_counter()
    wp.launch(_incoherent, dim=w * h, inputs=[mesh, view_gpu, w, h, hits], device=device)
    wp.synchronize_device(device)
    dt = time.perf_counter() - t
    nrays = int(hits.numpy().sum()) + w * h   # hits, plus each path's final (missing) ray roughly
    return {"coherent_rays_per_s": coh, "incoherent_rays_per_s": nrays / dt}

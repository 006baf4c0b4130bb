"""radparse.rtmesh against real Radiance: meshes made by real obj2mesh (a small
height field, radiance-test's cab.obj and its woman figure) checked with real
rtrace hits, real getbbox, real obj2mesh -v statistics and the .obj input itself."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from radiance_tools import SCENES, run
from radparse.errors import RadError
from radparse.rtmesh import MT_N, MT_UV, decodedir, encodedir, parse_mesh, read_mesh

RT = SCENES / "radiance-test"


def tiny_obj(n=24):
    """A bent height field with normals, uv and two materials: > 256 vertices,
    so several patches and joiner triangles."""
    v, vn, vt, f = [], [], [], []
    for i in range(n + 1):
        for j in range(n + 1):
            x, y = i / n * 2 - 1, j / n * 2 - 1
            v.append((x, y, 0.3 * np.sin(2 * x) * np.cos(3 * y)))
            g = np.array([-0.6 * np.cos(2 * x) * np.cos(3 * y), 0.9 * np.sin(2 * x) * np.sin(3 * y), 1.0])
            vn.append(g / np.linalg.norm(g))
            vt.append((i / n * 3 + 0.5, j / n * 2 - 0.25))
    lines = [f"v {a:.9g} {b:.9g} {c:.9g}" for a, b, c in v]
    lines += [f"vn {a:.9g} {b:.9g} {c:.9g}" for a, b, c in vn]
    lines += [f"vt {a:.9g} {b:.9g}" for a, b in vt]
    k = lambda i, j: i * (n + 1) + j + 1
    for i in range(n):
        lines.append(f"usemtl {'red' if i < n // 2 else 'blue'}")
        for j in range(n):
            q = [k(i, j), k(i + 1, j), k(i + 1, j + 1), k(i, j + 1)]
            lines.append("f " + " ".join(f"{a}/{a}/{a}" for a in q))
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    d = tmp_path_factory.mktemp("mesh")
    (d / "tiny.obj").write_text(tiny_obj())
    (d / "tiny.mat").write_text("void plastic red\n0\n0\n5 .8 .1 .1 0 0\n"
                                "void plastic blue\n0\n0\n5 .1 .1 .8 0 0\n")
    run(["obj2mesh", "-a", "tiny.mat", "tiny.obj", "tiny.rtm"], cwd=d)
    run(["obj2mesh", str(RT / "cab.obj"), "cab.rtm"], cwd=d)
    return {"dir": d, "tiny": d / "tiny.rtm", "cab": d / "cab.rtm", "woman": RT / "woman.rtm",
            "tiny.obj": d / "tiny.obj", "cab.obj": RT / "cab.obj"}


def read_obj(path):
    v, vn, vt = [], [], []
    for line in open(path):
        w = line.split()
        if not w:
            continue
        if w[0] == "v":
            v.append([float(x) for x in w[1:4]])
        elif w[0] == "vn":
            vn.append([float(x) for x in w[1:4]])
        elif w[0] == "vt":
            vt.append([float(x) for x in w[1:3]])
    return np.array(v), np.array(vn) if vn else None, np.array(vt) if vt else None


def stats(path_obj, cwd, mat=None):
    """real obj2mesh -v statistics (printmeshstats)."""
    args = ["obj2mesh", "-v"] + (["-a", mat] if mat else []) + [str(path_obj), "/dev/null"]
    import subprocess
    from radiance_tools import BIN, env
    p = subprocess.run([str(BIN / args[0])] + args[1:], cwd=cwd, capture_output=True, env=env())
    t = p.stderr.decode()
    g = lambda pat: re.search(pat, t).groups()
    return dict(nmats=int(g(r"(\d+) materials")[0]), npatches=int(g(r"(\d+) patches")[0]),
                verts=[float(x) for x in g(r"(\d+) vertices \(([\d.]+)% w/ normals, ([\d.]+)% w/ uv\)")],
                tris=[float(x) for x in g(r"(\d+) triangles \(([\d.]+)% local, ([\d.]+)% joiner\)")],
                leaves=[float(x) for x in g(r"(\d+) leaves in octree \(([\d.]+)% empty, ([\d.]+) avg")])


@pytest.mark.parametrize("name,mat", [("tiny", "tiny.mat"), ("cab", None)])
def test_matches_obj2mesh_statistics(meshes, name, mat):
    m = read_mesh(str(meshes[name]))
    s = stats(meshes[name + ".obj"], meshes["dir"], mat)
    assert len(m.materials) == s["nmats"] and m.npatches == s["npatches"]
    V, T = len(m.vertices), len(m.triangles)
    assert s["verts"] == [V, round(100 * m.has_normal.sum() / V, 1), round(100 * m.has_uv.sum() / V, 1)]
    assert s["tris"][0] == T
    assert s["tris"][1] == round(100 * np.sum(m._kind == 0) / T, 1)
    assert s["tris"][2] == round(100 * np.sum(m._kind == 1) / T, 1)
    t = m.tree
    assert s["leaves"][0] == t.nfull + t.nempty
    assert s["leaves"][1] == round(100 * t.nempty / (t.nfull + t.nempty), 1)
    assert s["leaves"][2] == round(len(t.objects) / t.nfull, 2)
    # every triangle is in some leaf of the mesh octree, and leaves hold only triangles
    assert set(m.triangle_index(t.objects).tolist()) == set(range(T))


@pytest.mark.parametrize("name", ["tiny", "cab"])
def test_vertices_match_obj_input(meshes, name):
    m = read_mesh(str(meshes[name]))
    v, vn, vt = read_obj(meshes[name + ".obj"])
    q = m.cusize / 2 ** 32                                # the position quantum
    # each mesh vertex is an .obj vertex, within the quantum
    d = np.abs(m.vertices[:, None, :] - v[None, :, :]).max(axis=2)
    k = d.argmin(axis=1)
    assert np.all(d[np.arange(len(k)), k] <= q + 1e-12 * m.cusize)
    if name == "tiny":
        assert len(set(k.tolist())) == len(v) == len(m.vertices)
        nv = vn / np.linalg.norm(vn, axis=1)[:, None]
        assert np.all(np.abs(m.normals - nv[k]).max(axis=1) < 2e-4)      # dircode: < 0.0058 degree
        du = (m.uvlim[1] - m.uvlim[0]) / 2 ** 32 + 2e-9 * np.abs(m.uvlim).max()   # uvlim is a putflt
        assert np.all(np.abs(m.uv - vt[k]) <= du)
        assert sorted(m.materials.names) == ["blue", "red"]
        assert set(m.material.tolist()) == {0, 1}
        assert np.all(m.tri_flags() == 1 | MT_N | MT_UV)
        # the red half (x < 0) has the red material
        cx = m.vertices[m.triangles].mean(axis=1)[:, 0]
        red = m.materials.names.index("red")
        assert np.all((m.material == red) == (cx < 0))
    else:
        assert m.normals is None and m.uv is None and len(m.materials) == 0
        assert np.all(m.material == -1)


def _mesh_octree(meshpath, d, uv=False):
    if uv:     # a glow whose colour is the local (u, v): rtrace -ov shows it
        rad = ("void colorfunc uvpat\n4 Lu Lv 0 .\n0\n0\nuvpat glow uvglow\n0\n0\n4 1 1 1 0\n"
               f"uvglow mesh msh\n1 {meshpath}\n0\n0\n")
    else:
        rad = f"void plastic gray\n0\n0\n5 .5 .5 .5 0 0\ngray mesh msh\n1 {meshpath}\n0\n0\n"
    p = d / ("uv.rad" if uv else "m.rad")
    p.write_text(rad)
    o = d / ("uv.oct" if uv else "m.oct")
    o.write_bytes(run(["oconv", str(p)]))
    return o


def _our_hits(m, orgs, dirs):
    A, B, C = (m.vertices[m.triangles[:, k]] for k in range(3))
    e1, e2 = B - A, C - A
    out = []
    for o, d in zip(orgs, dirs):
        pv = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, pv)
        with np.errstate(all="ignore"):
            tv = o - A
            u = np.einsum("ij,ij->i", tv, pv) / det
            qv = np.cross(tv, e1)
            v = (qv @ d) / det
            t = np.einsum("ij,ij->i", e2, qv) / det
        ok = (u >= -1e-9) & (v >= -1e-9) & (u + v <= 1 + 1e-9) & (t > 1e-6)
        k = np.flatnonzero(ok)[np.argmin(t[ok])]
        out.append((k, t[k], np.array([1 - u[k] - v[k], u[k], v[k]])))
    return out


@pytest.mark.parametrize("name", ["tiny", "cab", "woman"])
def test_rtrace_hits_lie_on_our_triangles(meshes, name, tmp_path):
    m = read_mesh(str(meshes[name]))
    rng = np.random.default_rng(7)
    pick = rng.choice(len(m.triangles), 40, replace=False)
    w = rng.dirichlet([2, 2, 2], size=len(pick))
    targets = np.einsum("ij,ijk->ik", w, m.vertices[m.triangles[pick]])
    dirs = rng.normal(size=(len(pick), 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    orgs = targets + dirs * 2 * m.cusize
    dirs = -dirs
    inp = "".join(" ".join(f"{x:.17g}" for x in (*o, *d)) + "\n" for o, d in zip(orgs, dirs)).encode()
    res = np.frombuffer(run(["rtrace", "-h", "-fad", "-opnN", str(_mesh_octree(meshes[name], tmp_path))],
                            input=inp), dtype=np.float64).reshape(-1, 9)
    for (k, t, bw), o, d, r in zip(_our_hits(m, orgs, dirs), orgs, dirs, res):
        assert np.allclose(o + t * d, r[0:3], rtol=0, atol=1e-9 * m.cusize)
        a, b, c = m.vertices[m.triangles[k]]
        fn = np.cross(a - c, b - a)            # o_mesh.c: (v0 - v2) x (v1 - v0)
        fn /= np.linalg.norm(fn)
        assert np.allclose(fn, r[6:9], atol=1e-9)
        if m.normals is not None and m.has_normal[m.triangles[k]].all():
            nn = bw @ m.normals[m.triangles[k]]
            nn /= np.linalg.norm(nn)
            rod = -fn @ d
            if rod < 0:                        # the material turns the surface to the ray
                nn, rod = -nn, -rod
            newdot = -nn @ d
            if (newdot > 0) ^ (rod > 0):       # raynormal's orientation fix
                nn = nn + 2 * newdot * d
                nn /= np.linalg.norm(nn)
            assert np.allclose(nn, r[3:6], atol=1e-6)
        else:
            assert np.allclose(r[3:6], r[6:9], atol=1e-9) or np.allclose(r[3:6], -r[6:9], atol=1e-9)


def test_rtrace_uv_matches(meshes, tmp_path):
    m = read_mesh(str(meshes["tiny"]))
    rng = np.random.default_rng(11)
    xy = rng.uniform(-0.95, 0.95, size=(40, 2))
    orgs = np.column_stack([xy, np.full(len(xy), 3.0)])
    dirs = np.tile([0.0, 0.0, -1.0], (len(xy), 1))
    inp = "".join(" ".join(f"{x:.17g}" for x in (*o, *d)) + "\n" for o, d in zip(orgs, dirs)).encode()
    res = np.frombuffer(run(["rtrace", "-h", "-fad", "-ov", str(_mesh_octree(meshes["tiny"], tmp_path, uv=True))],
                            input=inp), dtype=np.float64).reshape(-1, 3)
    for (k, t, bw), r in zip(_our_hits(m, orgs, dirs), res):
        uv = bw @ m.uv[m.triangles[k]]
        assert np.allclose(uv, r[:2], rtol=1e-6, atol=1e-6)     # colours are float32


@pytest.mark.parametrize("name", ["tiny", "cab", "woman"])
def test_bbox_matches_getbbox(meshes, name, tmp_path):
    m = read_mesh(str(meshes[name]))
    p = tmp_path / "one.rad"
    p.write_text(f"void mesh m\n1 {meshes[name]}\n0\n0\n")
    got = [float(x) for x in run(["getbbox", "-h", str(p)]).split()]
    lo, hi = m.bbox()
    want = np.column_stack([lo, hi]).ravel()
    assert np.allclose(want, got, rtol=1e-5, atol=1e-5 * m.cusize)
    vlo, vhi = m.vertex_bbox()
    assert np.all(vlo >= lo) and np.all(vhi <= hi)


def test_woman_contents(meshes):
    """radiance-test's woman.rtm (a figure of scenes/standins.py, made by real ``obj2mesh -a woman.mat`` from
    its .obj on the standard input): the header, woman.mat's materials in its order, and as many triangles of
    each material as the .obj has faces under its usemtl."""
    m = read_mesh(str(meshes["woman"]))
    assert m.header == ["#?RADIANCE\n", "obj2mesh -a woman.mat\n"]
    mats = [line.split()[2] for line in (RT / "woman.mat").read_text().splitlines() if line.startswith("void")]
    assert m.materials.names == mats
    faces, current = {}, None
    for line in (RT / "woman.obj").read_text().splitlines():
        if line.startswith("usemtl "):
            current = line.split()[1]
        elif line.startswith("f "):
            faces[current] = faces.get(current, 0) + 1
    assert np.bincount(m.material, minlength=len(mats)).tolist() == [faces.get(n, 0) for n in mats]
    assert m.has_normal.all() and m.has_uv.all()
    assert m.triangles.dtype == np.int32 and m.triangles.shape[1] == 3
    assert m.triangles.min() >= 0 and m.triangles.max() < len(m.vertices)


def test_dircode_roundtrip():
    rng = np.random.default_rng(5)
    v = rng.normal(size=(5000, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    v[:6] = np.vstack([np.eye(3), -np.eye(3)])
    c = encodedir(v)
    assert np.all(c != 0)
    d = decodedir(c)
    ang = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", v, d), -1, 1)))
    assert ang.max() < 0.0058 * 1.01
    assert np.array_equal(decodedir([0]), np.zeros((1, 3)))


# ---- bad input -----------------------------------------------------------------
@pytest.fixture(scope="module")
def tiny_bytes(meshes):
    return meshes["tiny"].read_bytes()


@pytest.mark.parametrize("frac", [0.01, 0.1, 0.3, 0.6, 0.9, 0.999])
def test_truncated_mesh(tiny_bytes, frac):
    h = tiny_bytes.index(b"\n\n") + 2
    n = h + int(frac * (len(tiny_bytes) - h))
    with pytest.raises(RadError, match="truncated mesh") as e:
        parse_mesh(tiny_bytes[:n], "t.rtm")
    assert e.value.where.startswith("t.rtm:byte ")


def test_bad_mesh_data(tiny_bytes, tmp_path):
    h = tiny_bytes.index(b"\n\n") + 2
    bad = bytearray(tiny_bytes)
    bad[h:h + 2] = (287).to_bytes(2, "big")           # an octree's magic number
    with pytest.raises(RadError, match="incompatible mesh format") as e:
        parse_mesh(bytes(bad), "b.rtm")
    assert e.value.where == f"b.rtm:byte {h}"
    with pytest.raises(RadError, match="not a mesh"):
        parse_mesh(tiny_bytes.replace(b"Radiance_tmesh", b"Radiance_octre", 1), "b.rtm")
    with pytest.raises(RadError, match="cannot open mesh file"):
        read_mesh(str(tmp_path / "none.rtm"))


def test_bad_patch_flags(tiny_bytes):
    m = parse_mesh(tiny_bytes, "x")
    start = int(m._P[1, 0])                            # the second patch's flag byte
    bad = bytearray(tiny_bytes)
    bad[start] = 0x10
    with pytest.raises(RadError, match="bad patch flags") as e:
        parse_mesh(bytes(bad), "b.rtm")
    assert e.value.where == f"b.rtm:byte {start}"
    bad = bytearray(tiny_bytes)
    assert m._P[-1, 2] < 255 and m._P[-1, 6] > 0
    bad[int(m._P[-1, 7])] = 0xff                       # a local vertex index past the last patch
    with pytest.raises(RadError, match="bad local triangle index"):
        parse_mesh(bytes(bad), "b.rtm")


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_random_damage_raises_raderror_only(data, tiny_bytes):
    b = bytearray(tiny_bytes)
    for _ in range(data.draw(st.integers(0, 6))):
        i = data.draw(st.integers(0, len(b) - 1))
        b[i] = data.draw(st.integers(0, 255))
    if data.draw(st.booleans()):
        b = b[:data.draw(st.integers(0, len(b)))]
    try:
        m = parse_mesh(bytes(b), "fuzz.rtm")
    except RadError as e:
        assert e.where is None or e.where.startswith("fuzz.rtm")
    else:
        assert m.triangles.min() >= 0 and m.triangles.max() < len(m.vertices)


@pytest.mark.parametrize("view", [
    ["-vf", "inside.vf"],                                                         # mesh.rif's views
    ["-vtc", "-vp", "-5", "2.5", ".5", "-vd", "1", "0", "0", "-vh", "360", "-vv", "65"],
    ["-vtc", "-vp", "-6", "2.5", "2.1", "-vd", "1", "0", "-1.7", "-vh", "120", "-vv", "70"]])
def test_radiance_test_mesh_scene(tmp_path, view):
    """Radiance's own test of triangle-mesh instances (test/renders mesh.rif: two circles of nine women
    from woman.rtm, one in chrome, under the IES fixture) in its three views, per pixel against real rpict
    at -ab 0 (-st 1: chrome's highlights are not sampled).  A mirror ray between two chrome women's smooth
    normals can hop a few millimetres (float32 against Radiance's double) and land on a neighbouring
    pixel's surface, so the per-pixel test allows each pixel the best of real rpict's pixel and its eight
    neighbours (radcompare.shifted_errors), and at most 0.5% of the pixels beyond 1.5 without that shift."""
    import shutil
    import radcompare
    from radiance_tools import rpict_and_ours
    rt = SCENES / "radiance-test"
    files = ["basic.mat", "chrome.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad", "rect_fixture.rad"]
    for f in files + ["woman.rad", "woman.rtm", "rect_fixture.dat", "inside.vf"]:
        shutil.copy(rt / f, tmp_path / f)
    (tmp_path / "women.rad").write_text(
        "!xform -n plainclothes -s 1.5 -rx 90 -rz -80 -t 1 0 0 -a 9 -rz 40 -i 1 -t -5 2.5 0 ./woman.rad\n"
        "!xform -m chrome -n shiny -s 1.5 -rx 90 -rz -105 -t 1 0 0 -rz 20 -a 9 -rz 40 -i 1 -t -5 2.5 0 "
        "./woman.rad\n")
    (tmp_path / "mesh.oct").write_bytes(run(["oconv", "-f", *files[:5], "women.rad", files[5]], cwd=tmp_path))
    args = [*view, "-x", "64", "-y", "64", "-ps", "1", "-pj", "0", "-ab", "0", "-st", "1", "-w-"]
    ours, theirs = rpict_and_ours(args, tmp_path / "mesh.oct", tmp_path)
    radcompare.assert_matches(ours, theirs, per_pixel=False)
    shifted = radcompare.shifted_errors(ours, theirs)
    assert np.sqrt((shifted ** 2).mean()) <= 0.1 and shifted.max() <= 1.5
    err = radcompare.errors(ours, theirs)
    assert (err > 1.5).mean() <= 0.005, f"{(err > 1.5).sum()} pixels beyond 1.5"

"""radparse.octree (and radparse.portio) against real Radiance: octrees made
by real oconv, their cubes as real getinfo -d prints them, their objects as
real xform re-prints the same scene, and the unfrozen octree's objects as
radparse.reader reads the scene files."""

from __future__ import annotations

import os
import shutil
import struct
from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from radiance_tools import SCENES, run
from radparse import portio
from radparse.errors import RadError
from radparse.octree import OCTMAGIC, parse_octree, read_octree
from radparse.otypes import OTYPES, TYPE_INDEX

RT = SCENES / "radiance-test"
INST_FILES = ["basic.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad", "porsches.rad",
              "spotlights.rad", "glowbulb.rad", "rect_fixture.rad"]
CASES = {
    "cornell": (SCENES / "cornell-box", ["cornell.rad"]),
    "goldball": (SCENES / "goldball", ["examp"]),
    "inst": (RT, INST_FILES),
    "dielectric": (RT, ["basic.mat", "diorama_walls.rad", "rect_opening.rad", "front_cap.rad",
                        "dielectric_pane.rad", "gymbal.rad", "rect_fixture.rad"]),
}


@pytest.fixture(scope="module")
def octs(tmp_path_factory):
    """name -> (scene dir, files, frozen octree path, unfrozen octree path)."""
    d = tmp_path_factory.mktemp("oct")
    out = {}
    for name, (cwd, files) in CASES.items():
        f = d / f"{name}_f.oct"
        u = d / f"{name}_u.oct"
        f.write_bytes(run(["oconv", "-f", *files], cwd=cwd))
        u.write_bytes(run(["oconv", *files], cwd=cwd))
        out[name] = (cwd, files, f, u)
    return out


# ---- an independent reader of xform's output --------------------------------
def _words(text: str):
    for line in text.splitlines():
        if line.lstrip().startswith("#"):
            continue
        i, n = 0, len(line)
        while i < n:
            c = line[i]
            if c.isspace():
                i += 1
            elif c in "\"'":
                j = line.index(c, i + 1)
                yield line[i + 1:j]
                i = j + 1
            else:
                j = i
                while j < n and not line[j].isspace():
                    j += 1
                yield line[i:j]
                i = j


def xform_dump(cwd, files, command=None):
    """(modifier name, type, name, sargs, reals) of every object, by real xform
    (of the files, or of a command's output)."""
    text = run(command + " | xform", cwd=cwd) if command else run(["xform", *files], cwd=cwd)
    w = list(_words(text.decode()))
    objs, k = [], 0
    while k < len(w):
        mod, typ, name = w[k:k + 3]
        k += 3
        if typ == "alias":
            objs.append((mod, typ, name, (w[k],), ()))
            k += 1
            continue
        ns = int(w[k]); sargs = tuple(w[k + 1:k + 1 + ns]); k += 1 + ns
        ni = int(w[k]); k += 1 + ni
        nr = int(w[k]); reals = tuple(float(x) for x in w[k + 1:k + 1 + nr]); k += 1 + nr
        objs.append((mod, typ, name, sargs, reals))
    return objs


def getinfo_cube(path):
    return [float(x) for x in run(["getinfo", "-d", str(path)]).decode().split(":")[-1].split()]


def assert_records_equal(scene, records, rtol=1e-9):
    assert len(scene) == len(records)
    for i, want in enumerate(records):
        got = scene.record(i)
        if want[1] == "alias" and not got[3]:
            # a pass-through alias keeps no string argument; its modifier is the referent
            assert got[1:3] == want[1:3]
            continue
        assert got[:4] == want[:4], (i, got, want)
        assert np.allclose(got[4], want[4], rtol=rtol, atol=1e-300), (i, got, want)


# ---- frozen octrees ------------------------------------------------------------
@pytest.mark.parametrize("name", list(CASES))
def test_frozen_matches_getinfo_and_xform(octs, name):
    cwd, files, f, u = octs[name]
    o = read_octree(str(f))
    assert o.frozen and o.objsize == 4
    assert [*o.cuorg, o.cusize] == getinfo_cube(f)
    assert o.header[0] == "#?RADIANCE\n" and o.header[1].startswith("oconv -f ")
    assert not any(h.startswith("FORMAT=") for h in o.header)
    assert o.type_names == list(OTYPES)
    assert len(o.scene) == o.nobjects
    assert_records_equal(o.scene, xform_dump(cwd, files))
    # modifiers are numbers of earlier modifiers (or void)
    om = o.scene.omod
    assert np.all((om == -1) | (om < np.arange(len(om))))


@pytest.mark.parametrize("name", list(CASES))
def test_frozen_equals_unfrozen(octs, name):
    cwd, files, f, u = octs[name]
    fr = read_octree(str(f))
    un = read_octree(str(u), cwd=str(cwd))
    assert un.files == files and not un.frozen
    assert un.header[1].startswith("oconv ")
    assert [*un.cuorg, un.cusize] == getinfo_cube(u)
    a, b = fr.scene, un.scene
    assert len(a) == len(b) == fr.nobjects == un.nobjects
    assert np.array_equal(a.otype, b.otype) and np.array_equal(a.omod, b.omod)
    assert a.names == b.names and a.sargs == b.sargs
    assert np.allclose(a.fargs, b.fargs, rtol=1e-9, atol=1e-300)
    assert np.array_equal(a.fstart, b.fstart)
    assert a.modtab == b.modtab
    for t in ("kinds", "set_start", "objects", "full_nodes"):
        assert np.array_equal(getattr(fr.tree, t), getattr(un.tree, t))


def test_goldball_redefinition_rebinds_modifier(octs):
    o = read_octree(str(octs["goldball"][2]))
    s = o.scene
    gold = [i for i, n in enumerate(s.names) if n == "gold"]
    assert [s.type_name(i) for i in gold] == ["metal2", "metal"]
    assert s.modtab["gold"] == gold[1]
    ball = s.names.index("ball")
    assert s.omod[ball] == gold[1]


def test_object_offset_into_existing_scene(octs):
    cwd, files, f, u = octs["cornell"]
    base = read_octree(str(f))
    again = read_octree(str(f), scene=base.scene)
    n = base.nobjects
    assert again.objorig == n and len(base.scene) == 2 * n
    om = base.scene.omod
    assert np.array_equal(np.where(om[n:] >= 0, om[n:] - n, -1), om[:n])
    assert np.array_equal(again.tree.objects - n, base.tree.objects)
    # the second definitions are equal to the first: the modifier table keeps the first
    assert all(v < n for v in base.scene.modtab.values())


def test_tree_counts_and_geometry(octs):
    o = read_octree(str(octs["inst"][2]))
    t = o.tree
    assert t.nnodes == t.ntree * 8 + 1
    assert t.nnodes == t.ntree + t.nfull + t.nempty
    # every surface (and instance) of the scene is in some leaf; nothing else is
    from radparse.otypes import in_octree
    ot = o.scene.otype
    surf = {i for i in range(len(ot)) if in_octree(int(ot[i]))}
    assert set(t.objects.tolist()) == surf
    kids = t.children()
    assert np.all(kids[t.kinds != 2] == -1)
    order, stack = [], [0]                   # walking the children gives pre-order back
    while stack:
        i = stack.pop()
        order.append(i)
        if t.kinds[i] == 2:
            stack.extend(kids[i][::-1].tolist())
    assert order == list(range(t.nnodes))
    for j in range(t.nfull):
        s = t.set(j)
        assert np.all(np.diff(s) > 0)          # sets are ascending


def _write_octree(o, objsize):
    """Serialise an Octree again (writeoct/writescene), to check nothing read was lost."""
    P = portio
    out = [("".join(o.header) + "FORMAT=Radiance_octree\n\n").encode()]
    out.append(P.putint(OCTMAGIC + objsize, 2))
    for v in (*o.cuorg, o.cusize):
        out.append(P.putstr("%.12g" % v))
    for f in o.files:
        out.append(P.putstr(f))
    out.append(P.putstr(""))
    out.append(P.putint(o.nobjects, objsize))
    t = o.tree
    j = 0
    for k in t.kinds.tolist():
        out.append(bytes([k]))
        if k == 1:
            s = t.set(j) - o.objorig
            j += 1
            out.append(P.putint(len(s), objsize))
            out.extend(P.putint(int(x), objsize) for x in s)
    if o.frozen:
        for n in o.type_names:
            out.append(P.putstr(n))
        out.append(P.putstr(""))
        tmap = {TYPE_INDEX[n]: i for i, n in enumerate(o.type_names) if n in TYPE_INDEX}
        s = o.scene
        for i in range(len(s)):
            out.append(P.putint(tmap[int(s.otype[i])], 1))
            m = int(s.omod[i])
            out.append(P.putint(m - o.objorig if m >= 0 else -1, objsize))
            out.append(P.putstr(s.names[i]))
            out.append(P.putint(len(s.sargs[i]), 2))
            out.extend(P.putstr(a) for a in s.sargs[i])
            r = s.reals(i)
            out.append(P.putint(len(r), 2))
            out.append(P.encode_flts(r))
        out.append(P.putint(-1, 1))
    return b"".join(out)


def test_porsche_roundtrip_bytes_and_8byte_objects():
    """porsche.octf (a frozen octree of real oconv, scenes/standins.py): its
    type table is Radiance 6.0a's, which radparse.otypes mirrors; written again
    from what we read, it is byte for byte the same file; written with 8-byte
    OBJECTs, it reads back the same."""
    path = RT / "porsche.octf"
    data = path.read_bytes()
    o = read_octree(str(path))
    assert [*o.cuorg, o.cusize] == getinfo_cube(path)
    assert tuple(o.type_names) == tuple(OTYPES)
    assert o.scene.counts()["polygon"] == (RT / "porsche.rad").read_text().count(" polygon ")     # obj2rad's
    assert o.header == ["#?RADIANCE\n", "oconv -f grey_metal.mat porsche.mat porsche.rad\n"]
    assert _write_octree(o, 4) == data
    o8 = parse_octree(_write_octree(o, 8), "porsche8.oct")
    assert o8.objsize == 8
    a, b = o.scene, o8.scene
    assert np.array_equal(a.otype, b.otype) and np.array_equal(a.omod, b.omod)
    assert np.array_equal(a.fargs, b.fargs) and a.names == b.names and a.sargs == b.sargs
    assert np.array_equal(o.tree.objects, o8.tree.objects)


def test_putflt_getflt_bitexact():
    rng = np.random.default_rng(3)
    vals = np.concatenate([rng.normal(size=2000) * 10.0 ** rng.integers(-30, 30, 2000),
                           [0.0, 1.0, -1.0, 0.5, 1e-300, -7.25, 2.0 ** 127, 3e38]])
    raw = portio.encode_flts(vals)
    bulk = portio.decode_flts(raw)
    one = np.array([portio.getflt(raw, 5 * i) for i in range(len(vals))])
    assert np.array_equal(bulk, one)
    ok = (np.abs(vals) > 1e-38) & (np.abs(vals) < 1.7e38)
    assert np.all(np.abs(bulk[ok] / vals[ok] - 1) < 1e-9)
    assert bulk[-2] == bulk[-1] == pytest.approx(2.0 ** 127)     # putflt clamps an overflow
    assert bulk[-4] == 0.0 and bulk[-8] == 0.0                  # underflow, zero
    # the C decoding, step by step, for one value
    m, e = struct.unpack(">ib", raw[:5])
    assert one[0] == ((m + .5 - (m < 0)) * (1. / 0x7fffffff)) * 2.0 ** e
    assert portio.getint(b"\xff\xfe", 0, 2) == -2 and portio.getint(b"\x01\x02\x03", 0, 3) == 0x010203
    assert list(portio.be_ints(b"\xff" * 3 + b"\x00\x00\x05", 3)) == [-1, 5]


# ---- unfrozen octrees: staleness -------------------------------------------------
GENBOX = "!genbox mat.white_wall box2 .1 .1 .1 | xform -t 0 0 -.4"


@pytest.fixture()
def unfrozen_copy(tmp_path):
    shutil.copy(SCENES / "cornell-box" / "cornell.rad", tmp_path / "cornell.rad")
    (tmp_path / "c.oct").write_bytes(run(["oconv", "cornell.rad", GENBOX],
                                         cwd=tmp_path))
    return tmp_path


def test_unfrozen_with_command(unfrozen_copy):
    o = read_octree("c.oct", cwd=str(unfrozen_copy))
    assert o.files == ["cornell.rad", GENBOX]
    boxes = xform_dump(unfrozen_copy, None, GENBOX[1:])
    assert len(boxes) == 6
    assert_records_equal(o.scene, xform_dump(unfrozen_copy, ["cornell.rad"]) + boxes)
    assert len(o.scene) == o.nobjects
    bare = read_octree(str(unfrozen_copy / "c.oct"), load_scene=False)
    assert bare.scene is None and bare.tree.nnodes == o.tree.nnodes


def test_stale_octree_object_count(unfrozen_copy):
    with open(unfrozen_copy / "cornell.rad", "a") as f:
        f.write("\nmat.white_wall sphere extra\n0\n0\n4 0 0 0 .1\n")
    with pytest.raises(RuntimeError, match=r"bad object count; octree stale\?"):   # real rtrace agrees
        run(["rtrace", "-h", "c.oct"], cwd=unfrozen_copy, input=b"")
    with pytest.raises(RadError, match=r"bad object count; octree stale\?") as e:
        read_octree("c.oct", cwd=str(unfrozen_copy))
    assert e.value.where.startswith("c.oct:byte ")


def test_stale_octree_modifier_in_tree(unfrozen_copy):
    p = unfrozen_copy / "cornell.rad"
    text = p.read_text()
    # the same number of objects, but a surface in the tree has become a material
    i = text.index("polygon")
    start = text.rindex("\n", 0, i) + 1
    end = text.index("\n\n", i)
    p.write_text(text[:start] + "void plastic notasurface\n0\n0\n5 .5 .5 .5 0 0" + text[end:])
    os.utime(unfrozen_copy / "c.oct", (1_000_000, 1_000_000))    # scene file newer than octree
    with pytest.raises(RuntimeError, match=r"modifier in tree; octree stale\?"):
        run(["rtrace", "-h", "c.oct"], cwd=unfrozen_copy, input=b"")
    with pytest.raises(RadError, match=r"modifier in tree; octree stale\?"):
        read_octree("c.oct", cwd=str(unfrozen_copy))


# ---- bad input ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def small(octs):
    return octs["cornell"][2].read_bytes()


def test_bad_magic(small):
    i = small.index(b"\n\n") + 2
    bad = small[:i] + b"\x01\x02" + small[i + 2:]
    with pytest.raises(RadError, match="incompatible octree format") as e:
        parse_octree(bad, "x.oct")
    assert e.value.where == f"x.oct:byte {i}"


def test_not_an_octree(small, tmp_path):
    with pytest.raises(RadError, match="not an octree"):
        parse_octree(b"\x00\x01binary", "x.oct")
    with pytest.raises(RadError, match="not an octree"):
        parse_octree(small.replace(b"Radiance_octree", b"Radiance_tmesh\0", 1), "x.oct")
    with pytest.raises(RadError, match="not an octree"):
        parse_octree(b"#?RADIANCE\nno end of header", "x.oct")
    with pytest.raises(RadError, match="cannot open octree file"):
        read_octree(str(tmp_path / "missing.oct"))


@pytest.mark.parametrize("frac", [0.05, 0.2, 0.5, 0.8, 0.99])
def test_truncated(small, frac):
    """Cut in the tree: "truncated octree" (a user error); cut in the frozen objects after it: getobj's
    system error, as rpict reports each (tests/test_fuzz.py compares the statuses)."""
    h = len(small.split(b"\n\n", 1)[0]) + 2
    n = h + int(frac * (len(small) - h))
    with pytest.raises(RadError, match="truncated octree|unexpected EOF in getobj") as e:
        parse_octree(small[:n], "t.oct")
    assert e.value.where.startswith("t.oct:byte ")
    in_objects = n > small.index(b"specpict\0\0")
    assert e.value.severity == ("system" if in_objects else "fatal")
    assert ("getobj" in e.value.message) == in_objects


def test_corrupt_frozen_objects(small):
    # the first object: its type byte follows the type table's "" terminator
    k = small.index(b"specpict\0\0") + len(b"specpict\0\0")
    bad = bytearray(small)
    bad[k] = 100
    with pytest.raises(RadError, match="unknown type") as e:
        parse_octree(bytes(bad), "c.oct")
    assert e.value.where == f"c.oct:byte {k}"
    bad = bytearray(small)
    bad[k + 1:k + 5] = (12345).to_bytes(4, "big")             # modifier number far out
    with pytest.raises(RadError, match="bad modifier number"):
        parse_octree(bytes(bad), "c.oct")
    bad = bytearray(small)
    bad[-1] = 3                                                # no terminator
    with pytest.raises(RadError, match="unexpected EOF in getobj"):
        parse_octree(bytes(bad), "c.oct")
    # a tree node of an unknown kind
    h = small.index(b"\n\n") + 4
    for _ in range(4):
        h = small.index(b"\0", h) + 1
    h += 1 + 4                                                 # files "" and object count
    bad = bytearray(small)
    bad[h] = 7
    with pytest.raises(RadError, match="damaged octree") as e:
        parse_octree(bytes(bad), "c.oct")
    assert e.value.where == f"c.oct:byte {h}"


def _refuse_commands(*a, **k):
    raise RadError("scene files not read in this test")


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_random_damage_raises_raderror_only(data, small_and_inst):
    blob = data.draw(st.sampled_from(small_and_inst))
    how = data.draw(st.sampled_from(["cut", "flip", "both"]))
    b = bytearray(blob)
    if how in ("flip", "both"):
        for _ in range(data.draw(st.integers(1, 8))):
            i = data.draw(st.integers(0, len(b) - 1))
            b[i] = data.draw(st.integers(0, 255))
    if how in ("cut", "both"):
        b = b[:data.draw(st.integers(0, len(b)))]
    with mock.patch("radparse.reader.read_scene", _refuse_commands):   # never run a damaged "!command"
        try:
            o = parse_octree(bytes(b), "fuzz.oct")
        except RadError as e:
            assert e.where is None or e.where.startswith("fuzz.oct")
        else:
            assert o.scene is None or len(o.scene) == o.nobjects


@pytest.fixture(scope="module")
def small_and_inst(octs):
    return [octs["cornell"][2].read_bytes(), octs["inst"][2].read_bytes(), octs["goldball"][2].read_bytes()]


def test_big_frozen_octree_is_fast(tmp_path):
    """A frozen octree of ~100k polygons decodes in well under a few seconds."""
    import time
    rng = np.random.default_rng(0)
    n = 100_000
    p = rng.uniform(-10, 10, size=(n, 3))
    tri = p[:, None, :] + rng.uniform(-.05, .05, size=(n, 3, 3))
    words = [f"{x:.6g}" for x in tri.ravel()]
    want = np.array([float(w) for w in words])
    lines = ["void plastic m\n0\n0\n5 .5 .5 .5 0 0\n"]
    lines += [f"m polygon t{i}\n0\n0\n9 " + " ".join(words[9 * i:9 * i + 9]) + "\n" for i in range(n)]
    (tmp_path / "big.rad").write_text("".join(lines))
    (tmp_path / "big.oct").write_bytes(run(["oconv", "-f", "big.rad"], cwd=tmp_path))
    t0 = time.perf_counter()
    o = read_octree(str(tmp_path / "big.oct"))
    dt = time.perf_counter() - t0
    assert len(o.scene) == n + 1 and o.scene.counts()["polygon"] == n
    assert np.allclose(o.scene.fargs[5:], want, rtol=1e-9, atol=1e-300)
    assert dt < 3.0, dt


def test_octree_from_command_and_stdin(octs, monkeypatch):
    cwd, files, f, u = octs["cornell"]
    want = read_octree(str(f))
    got = read_octree(f"!cat {f}")
    assert got.name == f"!cat {f}" and got.nobjects == want.nobjects
    assert got.scene.names == want.scene.names
    import io
    import sys
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(f.read_bytes())))
    got = read_octree("-")
    assert got.name == "standard input" and np.array_equal(got.scene.fargs, want.scene.fargs)

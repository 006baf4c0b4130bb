"""radparse.instance against real Radiance: world bounding boxes of instance
and mesh objects as real getbbox computes them, and file search as real
Radiance's getpath does it (probed with real getbbox)."""

from __future__ import annotations

import os
import shutil
import subprocess

import numpy as np
import pytest

from radiance_tools import BIN, LIB, SCENES, env, run
from radparse.errors import RadError
from radparse.instance import (DEFPATH, InstanceLoader, getpath, getrlibpath, resolve_instances,
                               scene_bbox)
from radparse.otypes import OBJ_INSTANCE, OBJ_MESH
from radparse.reader import read_bytes, read_scene

RT = SCENES / "radiance-test"


def getbbox(files, cwd, raypath=None):
    out = run(["getbbox", "-h", *files], cwd=cwd, raypath=raypath).split()
    v = np.array([float(x) for x in out])
    return v[0::2], v[1::2]


def assert_bbox(ours, theirs):
    (lo, hi), (glo, ghi) = ours, theirs
    # getbbox prints %9g: 6 significant digits
    for a, b in ((lo, glo), (hi, ghi)):
        assert np.all(np.abs(a - b) <= 6e-6 * np.maximum(np.abs(b), 1e-3)), (a, b)


@pytest.fixture()
def in_rt(monkeypatch):
    monkeypatch.chdir(RT)
    monkeypatch.setenv("RAYPATH", os.pathsep.join([".", str(LIB)]))


def test_porsches_bbox_and_cache(in_rt):
    s = read_scene(["porsches.rad"])
    loader = InstanceLoader()
    ins = resolve_instances(s, loader)
    assert [x.otype for x in ins] == [OBJ_INSTANCE, OBJ_INSTANCE]
    assert ins[0].octree is ins[1].octree and len(loader.octrees) == 1     # read once
    assert ins[0].scene.counts()["polygon"] == (RT / "porsche.rad").read_text().count(" polygon ")   # obj2rad's
    assert ins[0].xf.args == ("-rx", "90", "-s", ".15", "-t", "-4", "2", "1")
    assert ins[0].xf.sca == pytest.approx(0.15)
    assert_bbox(scene_bbox(s, ins), getbbox(["porsches.rad"], RT))
    assert all(os.path.realpath(x.path) == os.path.realpath(RT / "porsche.octf") for x in ins)


def test_women_meshes_bbox(in_rt, tmp_path):
    """mesh.rif's circle of women: xform -a of woman.rad, 9 mesh objects."""
    cmd = "!xform -n plainclothes -s 1.5 -rx 90 -rz -80 -t 1 0 0 -a 9 -rz 40 -i 1 -t -5 2.5 0 ./woman.rad"
    s = read_scene([cmd])
    loader = InstanceLoader()
    ins = resolve_instances(s, loader)
    assert len(ins) == 9 and all(x.otype == OBJ_MESH for x in ins)
    assert len(loader.meshes) == 1 and all(x.mesh is ins[0].mesh for x in ins)
    women = tmp_path / "women.rad"
    women.write_bytes(run(cmd[1:], cwd=RT))
    assert_bbox(scene_bbox(s, ins), getbbox([str(women)], RT))
    for x in ins[:3]:                               # and one by one
        one = tmp_path / "one.rad"
        one.write_text(f"void mesh w\n{len(s.sargs[x.index])} " + " ".join(s.sargs[x.index]) + "\n0\n0\n")
        assert_bbox((x.bbox_min, x.bbox_max), getbbox([str(one)], RT))


def test_instance_combined_scene_bbox(in_rt):
    files = ["porsches.rad", "!xform -rz 30 -t 1 1 0 woman.rad", "!xform -s 2 -mx woman.rad"]
    s = read_scene(files)
    ins = resolve_instances(s)
    assert_bbox(scene_bbox(s, ins), _gb_cmds(files))
    assert ins[-1].xf.mirrored and ins[-1].xf.sca == pytest.approx(2)


def _gb_cmds(files):
    text = b"".join(run(f[1:], cwd=RT) if f.startswith("!") else (RT / f).read_bytes() for f in files)
    p = subprocess.run([str(BIN / "getbbox"), "-h"], cwd=RT, input=text, capture_output=True, env=env())
    v = np.array([float(x) for x in p.stdout.split()])
    return v[0::2], v[1::2]


def test_missing_file_names_the_object(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("RAYPATH", str(tmp_path))
    text = b"# a test\n\nvoid instance nowhere\n1 nothere.oct\n0\n0\nvoid mesh nomesh\n1 nothere.rtm\n0\n0\n"
    (tmp_path / "t.rad").write_bytes(text)
    s = read_bytes(text, "t.rad")
    with pytest.raises(RadError, match='cannot find octree file "nothere.oct"') as e:
        resolve_instances(s)
    assert e.value.where == "t.rad:3"
    with pytest.raises(RuntimeError, match="cannot find octree"):      # real Radiance agrees
        run(["getbbox", "t.rad"], cwd=tmp_path, raypath=[tmp_path])
    with pytest.raises(RadError, match='cannot find mesh file "nothere.rtm"') as e:
        InstanceLoader().resolve_one(s, 1)
    assert e.value.where == "t.rad:7"


def test_bad_transform_and_arguments(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copy(RT / "porsche.octf", tmp_path / "p.oct")
    for sargs, msg in [("3 p.oct -s 0", "bad transform"), ("2 p.oct -rq", "bad transform"),
                       ("0", "bad # of arguments")]:
        text = f"void instance i\n{sargs}\n0\n0\n"
        (tmp_path / "t.rad").write_text(text)
        with pytest.raises(RuntimeError):                  # real getbbox fails too
            run(["getbbox", "t.rad"], cwd=tmp_path)
        with pytest.raises(RadError, match=msg) as e:
            resolve_instances(read_bytes(text.encode(), "t.rad"), searchpath=".")
        assert e.value.where == "t.rad:1"


def test_getpath_like_radiance(tmp_path, monkeypatch):
    """Where real getbbox finds (or misses) an instance octree, so do we."""
    (tmp_path / "lib" / "sub").mkdir(parents=True)
    (tmp_path / "work").mkdir()
    shutil.copy(SCENES / "radiance-test" / "porsche.octf", tmp_path / "lib" / "sub" / "p.oct")
    shutil.copy(SCENES / "radiance-test" / "porsche.octf", tmp_path / "work" / "here.oct")
    monkeypatch.chdir(tmp_path / "work")
    lib = str(tmp_path / "lib")
    cases = [  # (name, RAYPATH)
        ("sub/p.oct", lib), ("sub/p.oct", "."), ("here.oct", lib), ("here.oct", lib + ":"),
        ("here.oct", ":" + lib), ("here.oct", lib + "::/nonexistent"), ("./here.oct", lib),
        ("./sub/p.oct", lib), ("../lib/sub/p.oct", "/nonexistent"), (str(tmp_path / "lib/sub/p.oct"), "."),
        ("p.oct", lib + "/sub/"), ("here.oct", ""),
    ]
    for name, rp in cases:
        (tmp_path / "work" / "t.rad").write_text(f"void instance i\n1 {name}\n0\n0\n")
        e = dict(env())
        e["RAYPATH"] = rp
        real = subprocess.run([str(BIN / "getbbox"), "t.rad"], cwd=tmp_path / "work", env=e,
                              capture_output=True).returncode == 0
        ours = getpath(name, rp)
        assert (ours is not None) == real, (name, rp, ours)
        monkeypatch.setenv("RAYPATH", rp)
        assert getrlibpath() == rp
    monkeypatch.delenv("RAYPATH")
    assert getrlibpath() == DEFPATH
    assert getpath("here.oct", None) == "here.oct"
    assert getpath("sub/p.oct", lib, cwd=str(tmp_path / "work")) == os.path.join(tmp_path / "work", lib, "sub/p.oct")


def test_unfrozen_and_nested_instances(tmp_path, monkeypatch):
    """An instance octree that is not frozen re-reads its scene files (relative
    to the current directory); one that holds instances has them resolved."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("RAYPATH", ".")
    (tmp_path / "ball.rad").write_text("void plastic m\n0\n0\n5 .5 .5 .5 0 0\nm sphere b\n0\n0\n4 0 0 0 1\n")
    (tmp_path / "ball.oct").write_bytes(run(["oconv", "ball.rad"], cwd=tmp_path))
    (tmp_path / "two.rad").write_text("void instance b1\n5 ball.oct -t 3 0 0\n0\n0\n"
                                      "void instance b2\n5 ball.oct -s 2 -rz 45\n0\n0\n")
    (tmp_path / "two.oct").write_bytes(run(["oconv", "-f", "two.rad"], cwd=tmp_path))
    (tmp_path / "top.rad").write_text("void instance t\n7 two.oct -t 0 0 10 -rx 90\n0\n0\n"
                                      "void instance u\n2 two.oct -mz\n0\n0\n")
    s = read_scene(["top.rad"])
    loader = InstanceLoader()
    ins = resolve_instances(s, loader)
    assert len(loader.octrees) == 2
    assert ins[0].children is ins[1].children and len(ins[0].children) == 2
    ball = ins[0].children[0]
    assert not ball.octree.frozen and ball.octree.files == ["ball.rad"]
    assert ball.scene.names == ["m", "b"]
    assert_bbox(scene_bbox(s, ins), getbbox(["top.rad"], tmp_path, raypath=[tmp_path]))
    assert_bbox(scene_bbox(ins[0].scene, ins[0].children), getbbox(["two.rad"], tmp_path, raypath=[tmp_path]))

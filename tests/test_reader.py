"""The scene reader against real Radiance: the objects real oconv freezes
into an octree (types, names, modifier indices, string and real arguments)
must be exactly the objects radparse reads from the same .rad files."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from radiance_tools import SCENES, run
from radparse.errors import RadError
from radparse.octree import read_octree
from radparse.reader import read_bytes, read_scene

RT = SCENES / "radiance-test"

# (folder, scene files) as the scenes' own .rif files and README list them
SCENE_SETS = [
    ("cornell-box", ["cornell.rad"]),
    ("goldball", ["examp"]),
    ("radiance-test", ["basic.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad",
                       "porsches.rad", "spotlights.rad", "glowbulb.rad", "rect_fixture.rad"]),
    ("radiance-test", ["basic.mat", "patterns.mat", "diorama_walls.rad", "rect_opening.rad",
                       "front_cap.rad", "ballcompare.rad", "disks.rad", "spotcones.rad"]),
    ("radiance-test", ["basic.mat", "chrome.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad",
                       "!xform -n plainclothes -s 1.5 -rx 90 -rz -80 -t 1 0 0 "
                       "-a 9 -rz 40 -i 1 -t -5 2.5 0 ./woman.rad", "rect_fixture.rad"]),
    ("radiance-test", ["basic.mat", "diorama_walls.rad", "closed_end.rad", "front_cap.rad",
                       "glass_pane.rad", "antimatter_portal.rad", "bubble_in_cube.rad", "mirror.rad",
                       "torus.rad", "gymbal.rad", "mist.rad", "spotcones.rad", "trans_pane.rad"]),
    ("tutorial-rooms/room", ["materials.rad", "room.rad", "objects/Glazing.rad",
                             "!gendaylit 3 20 10:30EDT -m 75 -o 73.96 -a 40.78 -W 706 162"]),
]


def _frozen(folder: Path, files: list[str], tmp_path: Path) -> Path:
    oct_path = tmp_path / "frozen.oct"
    oct_path.write_bytes(run(["oconv", "-f", *files], cwd=folder, raypath=[folder]))
    return oct_path


def assert_same_objects(ours, theirs) -> None:
    assert len(ours) == len(theirs)
    np.testing.assert_array_equal(ours.otype, theirs.otype)
    np.testing.assert_array_equal(ours.omod, theirs.omod)
    assert ours.names == theirs.names
    assert ours.sargs == theirs.sargs
    np.testing.assert_array_equal(ours.fstart, theirs.fstart)
    # frozen octrees keep reals to putflt's 31-bit mantissa
    np.testing.assert_allclose(ours.fargs, theirs.fargs, rtol=2e-9, atol=0)


@pytest.mark.parametrize("folder,files", SCENE_SETS, ids=[f"{f}:{fs[-1][:20]}" for f, fs in SCENE_SETS])
def test_same_objects_as_oconv(folder, files, tmp_path, monkeypatch):
    where = SCENES / folder
    oct_path = _frozen(where, files, tmp_path)
    monkeypatch.chdir(where)
    monkeypatch.setenv("RAYPATH", f"{where}{os.pathsep}{os.environ['RAYPATH']}")
    ours = read_scene(files)
    theirs = read_octree(str(oct_path)).scene
    assert_same_objects(ours, theirs)


EDGE_CASES = b"""# edge cases of the scene language, each as Radiance reads them
void plastic red 0 0 5 .5 .1 .1 0 0   # a comment after an object
void 'plastic' "two words" 0 0 5 5. +.5 1E+0 -0 0
'two words' polygon p1 0 0 9 0 0 0 1 0 0 0 1 0
\t red\tpolygon p2 +0 00 9  0 0 1  1 0 1  0 1 1
red alias redder red
inherit alias reddest redder
red polygon "#notacomment" 0 0 9 0 0 2 1 0 2 0 1 2
void plastic red 0 0 5 .5 .1 .1 0 0
red polygon p3 0 0 9 0 0 3 1 0 3 0 1 3
void plastic red 0 0 5 .5 .1 .2 0 0
red ring r 0 0 8 0 0 0 0 0 1 0 1
void brightfunc pat 2 "a b" 'c' 0 1 7
pat plastic patterned 0 0 5 1 1 1 0 0
void mixfunc mix 4 red patterned mixer rayinit.cal 0 0
mix alias mixed red
patterned alias notpass patterned
reddest polygon p4 0 0 9 0 0 4 1 0 4 0 1 4
!echo 'red sphere s1 0 0 4 0 0 5 1' ; echo '# cmd comment'
redder sphere s2 0 0 4 0 0 6 1
"""


def test_edge_cases_same_as_oconv(tmp_path, monkeypatch):
    (tmp_path / "edge.rad").write_bytes(EDGE_CASES)
    oct_path = _frozen(tmp_path, ["edge.rad"], tmp_path)
    monkeypatch.chdir(tmp_path)
    ours = read_scene(["edge.rad"])
    assert_same_objects(ours, read_octree(str(oct_path)).scene)
    assert ours.names[2] == "p1" and ours.sargs[ours.names.index("pat")] == ("a b", "c")


def test_unfrozen_octree_rereads_the_files(tmp_path, monkeypatch):
    where = SCENES / "cornell-box"
    oct_path = tmp_path / "c.oct"
    oct_path.write_bytes(run(["oconv", str(where / "cornell.rad")]))
    frozen = _frozen(where, ["cornell.rad"], tmp_path)
    assert_same_objects(read_octree(str(oct_path)).scene, read_octree(str(frozen)).scene)


def test_stdin(monkeypatch):
    import io
    import sys
    data = (SCENES / "cornell-box" / "cornell.rad").read_bytes()
    monkeypatch.setattr(sys, "stdin", type("S", (), {"buffer": io.BytesIO(data)})())
    assert_same_objects(read_scene(["-"]), read_bytes(data, "cornell.rad"))


# ---- bad input: one RadError naming file and line -------------------------
BAD = [
    (b"void plastic m 0 0 5 1 1 1 0 0\nm polygon p 0 0 9 0 0 0 1 0 0 0 x 0\n", 2, 'bad real argument "x"'),
    (b"void plastic m 0 0 5 1 1 1 0 0\n\nnope polygon p 0 0 9 0 0 0 1 0 0 0 1 0\n", 3, 'undefined modifier "nope"'),
    (b"void plastic m 0 0 5 1 1 1 0 0\nm polygonal p 0 0 9 0 0 0 1 0 0 0 1 0\n", 2, 'unknown type "polygonal"'),
    (b"void plastic m 0 0 5 1 1 1\n", 1, "unexpected end of file"),
    (b"void plastic m 0 1 5 1 1 1 0 0\n", 1, "integer arguments"),
    (b"void plastic m 0 0 five 1 1 1 0 0\n", 1, "bad real argument count"),
    (b"void plastic m -1 0 5 1 1 1 0 0\n", 1, "bad string argument count"),
    (b"inherit plastic m 0 0 5 1 1 1 0 0\n", 1, "inappropriate use of 'inherit'"),
    (b"void alias m nothing\n", 1, 'bad reference "nothing"'),
    (b"void plastic m 0 0 5 1 1 1 0 0 m sphere s 0 0 4 0 0 0 1e\n", 1, 'bad real argument "1e"'),
]


@pytest.mark.parametrize("data,line,message", BAD)
def test_bad_input_names_file_and_line(data, line, message, tmp_path, monkeypatch):
    (tmp_path / "bad.rad").write_bytes(data)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RadError) as e:
        read_scene(["bad.rad"])
    assert message in str(e.value)
    assert e.value.where == f"bad.rad:{line}"
    # real oconv refuses the same input
    proc = subprocess.run([shutil.which("oconv") or "oconv", "bad.rad"], capture_output=True, cwd=tmp_path)
    assert proc.returncode != 0


def test_missing_file():
    with pytest.raises(RadError, match='cannot open scene file "no/such.rad"'):
        read_scene(["no/such.rad"])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_random_damage_never_crashes(data):
    """Random damage to a real scene file: we read it or raise RadError."""
    text = bytearray((SCENES / "cornell-box" / "cornell.rad").read_bytes())
    for _ in range(data.draw(st.integers(1, 4))):
        if not text:
            text = bytearray(b"x")
        i = data.draw(st.integers(0, len(text) - 1))
        kind = data.draw(st.sampled_from(["cut", "byte", "drop"]))
        if kind == "cut":
            del text[i:]
            if not text:
                text = bytearray(b"x")
        elif kind == "byte":
            text[i] = data.draw(st.sampled_from(b"x!#\"' \n0-.e9"))
        else:
            del text[i:i + data.draw(st.integers(1, 20))]
    text = bytes(text).replace(b"!", b"#")   # never run random shell commands
    try:
        read_bytes(text, "damaged.rad")
    except RadError as e:
        assert e.where and e.where.startswith("damaged.rad:")


def test_parallel_reading_equals_sequential(tmp_path, monkeypatch):
    """Big files of plain objects are split over processes (plainrun); the
    objects, their numbering and modifier bindings equal real oconv's."""
    import radparse.reader as reader
    rng = np.random.default_rng(3)
    lines = ["# a generated scene\nvoid plastic a 0 0 5 .5 .5 .5 0 0\n"]
    for i in range(6000):
        if i % 1500 == 700:          # a redefinition part way: later objects bind to it
            lines.append(f"void plastic a 0 0 5 .{i % 9} .5 .5 0 0\n# comment {i}\n")
        if i % 2000 == 1000:
            lines.append(f"a plastic b{i} 0 0 5 .1 .2 .3 0 0\n")
        m = "b" + str(1000 + 2000 * ((i - 1000) // 2000)) if i > 1000 and i % 3 == 0 else "a"
        x, y = rng.uniform(0, 10, 2)
        lines.append(f"{m} polygon p{i}\n0\n0\n9\t{x:.5g} {y:.5g} 0  {x + 1:.5g} {y:.5g} 0\n  {x:.5g} {y + 1:.5g} .5\n")
    (tmp_path / "gen.rad").write_text("".join(lines))
    monkeypatch.chdir(tmp_path)
    from radparse.plainrun import parse_parallel
    runs = parse_parallel((tmp_path / "gen.rad").read_bytes(), 2)
    assert runs is not None and len(runs) == 2          # the parallel path is taken
    monkeypatch.setattr(reader, "PARALLEL_MIN", 1)
    par = read_scene(["gen.rad"])
    monkeypatch.setattr(reader, "PARALLEL_MIN", 1 << 62)
    seq = read_scene(["gen.rad"])
    assert_same_objects(par, seq)
    assert par.modtab == seq.modtab
    assert_same_objects(par, read_octree(str(_frozen(tmp_path, ["gen.rad"], tmp_path))).scene)
    assert par.where(5000) == seq.where(5000)


def test_benchmark_scenes_same_as_oconv(tmp_path, monkeypatch):
    """The two benchmark scenes (bench/make_bench_scenes.py): every object as
    real oconv freezes it, and the cube getinfo -d prints."""
    import subprocess
    import sys
    from radparse.geometry import bounding_cube
    root = Path(__file__).resolve().parents[1]
    subprocess.run([sys.executable, str(root / "bench" / "make_bench_scenes.py"), str(tmp_path)], check=True,
                   stdout=subprocess.DEVNULL)
    monkeypatch.chdir(tmp_path)
    for name in ("office", "hall"):
        frozen = _frozen(tmp_path, [f"{name}.rad"], tmp_path)
        ours = read_scene([f"{name}.rad"])
        assert_same_objects(ours, read_octree(str(frozen)).scene)
        cube = run(["getinfo", "-d", str(frozen)]).decode().split(":")[1].split()
        org, size = bounding_cube(ours)
        assert [f"{v:.12g}" for v in (*org, size)] == cube

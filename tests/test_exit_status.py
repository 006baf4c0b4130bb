"""rpict's exit status and error class for input and output that cannot be used, each against real rpict:
1 and "fatal" for a user error, 2 and "system" for a file that cannot be found, opened or written; one line
on stderr, nothing on stdout, and no output file left.  Outputs that cannot be written are found before
the scene is rendered, as rpict opens them first."""

from __future__ import annotations

import subprocess

import pytest

from radiance_tools import BIN, env, run
from rpict_gpu.cli import run as rpict_gpu

LAMP = "void light bright 0 0 3 10 10 10\nbright sphere lamp 0 0 4 0 0 3 .3\n"
BALL = "p plastic m 0 0 5 .5 .5 .5 0 0\nm sphere s 0 0 4 0 0 0 1\n"
VIEW = ["-x", "8", "-y", "8", "-vp", "0", "-5", "0", "-vd", "0", "1", "0"]
CASES = {
    # name: (scene text, options)
    "function-file": ("void brightfunc p 2 f nosuch.cal 0 0\n" + BALL, []),
    "data-file": ("void brightdata p 4 corr nosuch.dat . Px 0 0\n" + BALL, []),
    "picture-file": ("void colorpict p 7 red green blue nosuch.hdr . Px Py 0 0\n" + BALL, []),
    "text-file": ("void brighttext p 2 helvet.fnt nosuch.txt 0 11 0 0 0 1 0 0 0 0 1 1 0\n" + BALL, []),
    "output-folder": (BALL.replace("p plastic", "void plastic"), ["-o", "nosuch/x.hdr"]),
    "output-exists": (BALL.replace("p plastic", "void plastic"), ["-o", "s.rad"]),
    "z-file-folder": (BALL.replace("p plastic", "void plastic"), ["-z", "nosuch/z.dat"]),
    "ambient-file-folder": (BALL.replace("p plastic", "void plastic"), ["-ab", "1", "-af", "nosuch/a.amb"]),
    "view-file": (BALL.replace("p plastic", "void plastic"), ["-vf", "nosuch.vf"]),
    "bad-option": (BALL.replace("p plastic", "void plastic"), ["-vq"]),
}


@pytest.mark.parametrize("case", list(CASES))
def test_error_status_and_class_as_rpict(case, tmp_path, monkeypatch, capsys):
    text, opts = CASES[case]
    (tmp_path / "s.rad").write_text(LAMP + text)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "s.rad"], cwd=tmp_path))
    args = [*VIEW, *opts, "s.oct"]
    theirs = subprocess.run([str(BIN / "rpict"), *args], cwd=tmp_path, capture_output=True, env=env())
    their_class = next(ln for ln in theirs.stderr.decode().splitlines() if ln.startswith("rpict: "))
    for made in ("nosuch", "x.hdr", "z.dat", "a.amb"):
        assert not (tmp_path / made).exists()
    monkeypatch.chdir(tmp_path)
    from rpict_gpu import render
    monkeypatch.setattr(render, "render", lambda *a, **k: pytest.fail("rendered before failing"))
    rc = rpict_gpu(args)
    out, err = capsys.readouterr()
    assert rc == theirs.returncode != 0, theirs.stderr.decode()
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("rpict-gpu: "), err
    assert lines[0].split(" - ")[0].split()[-1] == their_class.split(" - ")[0].split()[-1]   # fatal / system
    assert out == ""
    assert (tmp_path / "s.rad").read_text() == LAMP + text                                 # not clobbered


def test_bad_command_status_is_a_warning_as_rpict(tmp_path, capsys, monkeypatch):
    """A scene's !command that fails: rpict warns ("bad status") and renders what it wrote."""
    (tmp_path / "s.rad").write_text(LAMP + BALL.replace("p plastic", "void plastic") + "!exit 3\n")
    (tmp_path / "s.oct").write_bytes(run(["oconv", "s.rad"], cwd=tmp_path))
    theirs = subprocess.run([str(BIN / "rpict"), *VIEW, "s.oct"], cwd=tmp_path, capture_output=True, env=env())
    assert theirs.returncode == 0 and b'warning - bad status from "!exit 3"' in theirs.stderr
    monkeypatch.chdir(tmp_path)
    assert rpict_gpu([*VIEW, "-o", "ours.hdr", "s.oct"]) == 0
    assert 'rpict-gpu: warning - bad status from "!exit 3"' in capsys.readouterr().err


@pytest.mark.parametrize("ab", ["0", "1"])
@pytest.mark.parametrize("scene", ["glow-sky", "unlit"])
def test_no_light_sources_warning_as_rpict(scene, ab, tmp_path, capsys, monkeypatch):
    """rpict 6.0a warns "no light sources found" for a scene lit only by a glow sky at -ab 0 only, and for
    a scene without any light source at every -ab."""
    sky = "void glow g 0 0 4 1 1 1 0\ng source sky 0 0 4 0 0 1 180\n" if scene == "glow-sky" else ""
    (tmp_path / "s.rad").write_text(sky + BALL.replace("p plastic", "void plastic"))
    (tmp_path / "s.oct").write_bytes(run(["oconv", "s.rad"], cwd=tmp_path))
    args = [*VIEW, "-ab", ab, "-aa", "0", "-ad", "16", "s.oct"]
    theirs = subprocess.run([str(BIN / "rpict"), *args], cwd=tmp_path, capture_output=True, env=env())
    monkeypatch.chdir(tmp_path)
    assert rpict_gpu([*args[:-1], "-o", "ours.hdr", "s.oct"]) == 0
    said = "no light sources found" in capsys.readouterr().err
    assert said == (b"no light sources found" in theirs.stderr)

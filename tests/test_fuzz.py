"""A fuzz corpus: damaged copies of a small scene's inputs, each rendered as a user would (cli.main, the
command's own error handling), beside real rpict on the same input.

The inputs: a frozen and a plain octree, a triangle mesh (obj2mesh), an ambient file (rpict -af), a picture
texture, a .cal file, a view file and option lines.  Each is truncated at random places and has random
bytes changed (seeded, so the corpus is the same every run; CASES counts it).  Every case ends either
with a picture (finite values) or with one line in rpict's style ("fatal - " or "system - ") and rpict's
exit status (1 or 2); never an internal error or a traceback, a hang (each case has TIME_LIMIT seconds),
anything on stdout, an output file from a failed run, or a changed input file.  Where real rpict fails
with a user or system error, ours fails too, with the same status."""

from __future__ import annotations

import shutil
import signal
import subprocess

import numpy as np
import pytest

from radiance_tools import BIN, SCENES, env, run

TIME_LIMIT = 60
SCENE = """
void plastic white 0 0 5 .7 .7 .7 0 0
void light bright 0 0 3 20 20 20
void brightfunc rings 2 ring rings.cal 0 0
rings plastic ringed 0 0 5 .6 .5 .4 0 0
void colorpict flower 7 red green blue flower.hdr . Px/4 Pz/3 0 0
flower plastic painted 0 0 5 .8 .8 .8 0 0
!genbox white room 6 6 3 -i
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
ringed sphere ball 0 0 4 4 3 .6 .6
painted polygon picture 0 0 12 .01 1 .5  .01 4 .5  .01 4 2.5  .01 1 2.5
void mesh vase 1 vase.rtm 0 0
"""
RINGS_CAL = "ring = .5 + .5 * sin(8 * sqrt((Px - 4) * (Px - 4) + (Py - 3) * (Py - 3)));\n"
VIEW_FILE = "rview -vtv -vp 5.5 .5 1.6 -vd -1 1 -.2 -vu 0 0 1 -vh 70 -vv 55\n"
OPTIONS = "-x 8 -y 8 -ps 1 -pj 0 -dj 0 -ab 0\n"
BASE = ["-x", "8", "-y", "8", "-ps", "1", "-pj", "0", "-dj", "0", "-vf", "view.vf"]


def _damaged(data: bytes, rng, kind: str) -> bytes:
    if kind == "truncated":
        return data[:int(rng.integers(0, len(data)))]
    out = bytearray(data)
    for _ in range(int(rng.integers(1, 6))):
        out[int(rng.integers(0, len(out)))] = int(rng.integers(0, 256))
    return bytes(out)


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    """The undamaged inputs in one folder: scene.rad and its files, scene.oct, frozen.oct, scene.amb."""
    d = tmp_path_factory.mktemp("fuzz")
    (d / "scene.rad").write_text(SCENE)
    (d / "rings.cal").write_text(RINGS_CAL)
    (d / "view.vf").write_text(VIEW_FILE)
    (d / "opts.txt").write_text(OPTIONS)
    shutil.copy(SCENES / "radiance-test" / "flower.hdr", d / "flower.hdr")
    shutil.copy(SCENES / "radiance-test" / "vase.rtm", d / "vase.rtm")
    (d / "scene.oct").write_bytes(run(["oconv", "scene.rad"], cwd=d))
    (d / "frozen.oct").write_bytes(run(["oconv", "-f", "scene.rad"], cwd=d))
    run(["rpict", *BASE, "-ab", "1", "-aa", ".3", "-ad", "32", "-as", "0", "-af", "scene.amb", "frozen.oct"], cwd=d)
    return d


# (the file damaged, the command line's arguments after BASE, how many cases of each damage)
TARGETS = {
    "frozen.oct": (["frozen.oct"], 5),
    "scene.oct": (["scene.oct"], 4),
    "vase.rtm": (["frozen.oct"], 4),
    "scene.amb": (["-ab", "1", "-aa", ".3", "-ad", "32", "-as", "0", "-af", "scene.amb", "frozen.oct"], 4),
    "flower.hdr": (["frozen.oct"], 4),
    "rings.cal": (["frozen.oct"], 4),
    "view.vf": (["frozen.oct"], 4),
    "opts.txt": (["@opts.txt", "frozen.oct"], 4),
}
CASES = [(target, kind, k) for target, (_, n) in TARGETS.items() for kind in ("truncated", "changed")
         for k in range(n)]


class _Hang(Exception):
    pass


def _ours(args, monkeypatch, capsysbinary) -> tuple[int, bytes, str]:
    """rpict-gpu's command (cli.main) in this process: exit status, stdout, stderr (as text: what is not
    UTF-8, as the damaged files' bytes are, replaced)."""
    from rpict_gpu import cli
    monkeypatch.setattr(cli, "_catch_signals", lambda: None)
    monkeypatch.setattr("sys.argv", ["rpict-gpu", *args])

    def hang(signum, frame):
        raise _Hang()
    old = signal.signal(signal.SIGALRM, hang)
    signal.alarm(TIME_LIMIT)
    try:
        cli.main()
        code = 0
    except SystemExit as e:
        code = int(e.code or 0)
    except _Hang:
        pytest.fail(f"no end after {TIME_LIMIT} s")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    out, err = capsysbinary.readouterr()
    return code, out, err.decode("utf-8", "replace")


@pytest.mark.parametrize("target,kind,k", CASES, ids=[f"{t}-{kind}-{k}" for t, kind, k in CASES])
def test_damaged_input(target, kind, k, corpus, tmp_path, monkeypatch, capsysbinary):
    for f in corpus.iterdir():
        shutil.copy(f, tmp_path / f.name)
    rng = np.random.default_rng([k, len(target), kind == "truncated"])
    (tmp_path / target).write_bytes(_damaged((corpus / target).read_bytes(), rng, kind))
    before = {f.name: f.read_bytes() for f in tmp_path.iterdir() if f.name != "scene.amb"}
    args = TARGETS[target][0]
    try:
        theirs = subprocess.run([str(BIN / "rpict"), *BASE, "-o", "theirs.hdr", *args], cwd=tmp_path, env=env(),
                                capture_output=True, timeout=TIME_LIMIT).returncode
    except subprocess.TimeoutExpired:
        theirs = None
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("RAYPATH", env()["RAYPATH"])
    code, out, err = _ours([*BASE, "-o", "ours.hdr", *args], monkeypatch, capsysbinary)
    assert out == b"" and "Traceback" not in err and "internal - " not in err, err
    assert {f: (tmp_path / f).read_bytes() for f in before} == before            # no input changed
    if code == 0:
        from rpict_gpu.picture import read_picture
        assert np.isfinite(read_picture(tmp_path / "ours.hdr").pixels).all()
    else:
        said = [ln for ln in err.splitlines() if " - " in ln and not ln.startswith("rpict-gpu: warning - ")]
        assert len(said) == 1 and said[0].startswith(("rpict-gpu: fatal - ", "rpict-gpu: system - ")), err
        assert code == (2 if " system - " in said[0] else 1)
        assert not (tmp_path / "ours.hdr").exists()
    if theirs in (1, 2):
        assert code == theirs, err

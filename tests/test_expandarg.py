"""radparse.expandarg against the real rpict.

rpict writes its (expanded) command line into the picture header, so the
header shows what Radiance's expandarg made of @file and $VAR words.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from radiance_tools import BIN, env, run
from radparse.errors import RadError
from radparse.expandarg import expand_args, expandarg, wordstring
from radparse.view import View, parse_view_option



@pytest.fixture()
def scene(tmp_path, monkeypatch) -> Path:
    """A tmp folder (the cwd) with a trivial octree made by the real oconv."""
    (tmp_path / "s.rad").write_text("void light l 0 0 3 1 1 1\nl sphere s 0 0 4 0 5 0 1\n")
    (tmp_path / "s.oct").write_bytes(run(["oconv", "s.rad"], cwd=tmp_path))
    monkeypatch.chdir(tmp_path)
    return tmp_path


def rpict(args: list[str], cwd: Path, extra_env: dict | None = None) -> subprocess.CompletedProcess:
    e = env()
    e.update(extra_env or {})
    return subprocess.run([str(BIN / "rpict")] + args, cwd=cwd, capture_output=True, env=e)


def rpict_command_line(args: list[str], cwd: Path, extra_env: dict | None = None) -> list[str]:
    """The words of the rpict line rpict writes into its header."""
    proc = rpict(args, cwd, extra_env)
    assert proc.returncode == 0, proc.stderr
    head = proc.stdout.partition(b"\n\n")[0].decode().split("\n")
    line = [h for h in head if h.startswith("rpict ")]
    assert len(line) == 1, head
    return line[0].split()[1:]


BASE = ["-x", "4", "-y", "4", "-ab", "0", "-ps", "8"]


def test_files_and_variables_like_rpict(scene, monkeypatch):
    (scene / "a.opt").write_text("-vh  30\t-vv\n\n 20 @b.opt $VIEWX\n  -vl 0.1")
    (scene / "b.opt").write_text("-vtc\r\n-vp 1 2 3\n")
    (scene / "empty.opt").write_text("  \n\t\n")
    vars = {"VIEWX": "-vs   0.25\n-vu 0 1 1", "EMPTYV": "", "ONE": "@empty.opt"}
    for k, v in vars.items():
        monkeypatch.setenv(k, v)
    args = BASE + ["@a.opt", "$EMPTYV", "-vo", "0.5", "@empty.opt", "$ONE", "$VIEWX", "s.oct"]
    ours = expand_args(args)
    theirs = rpict_command_line(args, scene, vars)
    assert ours[:-1] == theirs  # rpict does not write the octree name
    assert ours[-1] == "s.oct"


def test_octree_name_from_variable(scene, monkeypatch):
    monkeypatch.setenv("OCT", "s.oct")
    args = BASE + ["$OCT"]
    assert expand_args(args) == BASE + ["s.oct"]
    assert rpict(args, scene, {"OCT": "s.oct"}).returncode == 0


def test_quotes_are_not_special(scene):
    (scene / "q.opt").write_text('-vh "30" -vv \'20 \'\n')
    words = expand_args(["@q.opt"])
    assert words == ["-vh", '"30"', "-vv", "'20", "'"]
    with pytest.raises(RadError, match="command line error at '-vh'"):
        parse_view_option(words, 0, View())
    proc = rpict(BASE + ["@q.opt", "s.oct"], scene)
    assert proc.returncode != 0 and b"command line error at '-vh'" in proc.stderr


def test_missing_file(scene):
    with pytest.raises(RadError, match="cannot expand '@nofile.opt'"):
        expand_args(BASE + ["@nofile.opt", "s.oct"])
    proc = rpict(BASE + ["@nofile.opt", "s.oct"], scene)
    assert proc.returncode != 0 and b"cannot expand '@nofile.opt'" in proc.stderr


def test_file_is_not_searched_on_raypath(scene):
    sub = scene / "lib"
    sub.mkdir()
    (sub / "c.opt").write_text("-vh 30\n")
    with pytest.raises(RadError, match="cannot expand"):
        expand_args(["@c.opt"])
    e = env(raypath=[sub])
    proc = subprocess.run([str(BIN / "rpict")] + BASE + ["@c.opt", "s.oct"], cwd=scene, capture_output=True, env=e)
    assert proc.returncode != 0 and b"cannot expand '@c.opt'" in proc.stderr
    assert expand_args(["@lib/c.opt"]) == ["-vh", "30"]


def test_undefined_variable(scene, monkeypatch):
    monkeypatch.delenv("RPICT_GPU_UNDEFINED", raising=False)
    with pytest.raises(RadError, match=r"cannot expand '\$RPICT_GPU_UNDEFINED'"):
        expand_args(BASE + ["$RPICT_GPU_UNDEFINED", "s.oct"])
    proc = rpict(BASE + ["$RPICT_GPU_UNDEFINED", "s.oct"], scene)
    assert proc.returncode != 0 and b"cannot expand '$RPICT_GPU_UNDEFINED'" in proc.stderr


@pytest.mark.parametrize("word", ["@", "$"])
def test_bare_characters(scene, word):
    with pytest.raises(RadError, match="cannot expand"):
        expand_args([word])
    proc = rpict(BASE + [word, "s.oct"], scene)
    assert proc.returncode != 0 and b"cannot expand" in proc.stderr


def test_self_inclusion_is_an_error(scene):
    # (Radiance itself would loop for ever here.)
    (scene / "loop.opt").write_text("-vh 30 @loop.opt\n")
    with pytest.raises(RadError, match="nested too deeply"):
        expand_args(["@loop.opt"])


def test_expandarg_one_position(scene, monkeypatch):
    monkeypatch.setenv("TWO", "-vh 10 $TWO2")
    argv = ["rpict", "$TWO", "-vv", "5"]
    new, done = expandarg(argv, 1)
    assert done and new == ["rpict", "-vh", "10", "$TWO2", "-vv", "5"]
    assert expandarg(new, 2) == (new, False)
    assert expandarg(new, 10) == (new, False)


def test_wordstring():
    assert wordstring(" a\tb\n\nc\r\x0bd\x0c ") == ["a", "b", "c", "d"]
    assert wordstring("") == []

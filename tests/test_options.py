"""rpict_gpu.options against the real rpict (the pyradiance wheel's 6.0a).

The oracle is always real rpict: ``rpict ARGS -defaults`` prints the settings
that ARGS leave, so we parse the same words and compare the printed text line
for line; where rpict refuses ARGS, we must raise UsageError with its message;
the header line comes from a real (tiny) rendering.
"""

from __future__ import annotations

import io
import subprocess
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from radiance_tools import BIN, env
from rpict_gpu.options import (
    ACCELERAD_OPTIONS,
    RenderOptions,
    UsageError,
    defaults_text,
    fputword,
    header_args,
    parse_args,
    print_defaults,
    unhonoured,
    warn_unhonoured,
)

RPICT = BIN / "rpict"
ROOM = Path(__file__).resolve().parents[1] / "examples" / "room.oct"


# ---------------------------------------------------------------------------
# helpers


def real(args: list[str], cwd, extra_env: dict | None = None, stdin=subprocess.DEVNULL):
    e = env()
    if extra_env:
        e.update(extra_env)
    p = subprocess.run([str(RPICT), *args], cwd=cwd, env=e, stdin=stdin, capture_output=True)
    return p.returncode, p.stdout.decode(errors="surrogateescape"), p.stderr.decode(errors="surrogateescape")


def real_error(stderr: str) -> str:
    """The first fatal/system line of rpict's stderr, less 'rpict: '."""
    for line in stderr.splitlines():
        if line.startswith(("rpict: fatal - ", "rpict: system - ")):
            return line[len("rpict: "):]
    raise AssertionError(f"no error line in {stderr!r}")


def ours(args: list[str]) -> str:
    o, v, _ = parse_args(args)
    assert o.action == "defaults"
    return defaults_text(o, v, accelerad=False)


def check_same(args: list[str], cwd, extra_env: dict | None = None) -> None:
    """Real ``rpict ARGS -defaults`` and ours agree: same text, or the same
    error message (and the same parse warnings)."""
    argv = [*args, "-defaults"]
    rc, out, err = real(argv, cwd, extra_env)
    if rc == 0:
        o, v, _ = parse_args(argv)
        assert o.action == "defaults"
        assert defaults_text(o, v, accelerad=False).splitlines() == out.splitlines(), argv
        warns = [ln[len("rpict: warning - "):] for ln in err.splitlines() if ln.startswith("rpict: warning - ")]
        assert o.warnings == warns, argv
    else:
        with pytest.raises(UsageError) as ei:
            parse_args(argv)
        e = ei.value
        want = real_error(err)
        got = f"{e.severity} - {e.message}"
        # SYSTEM errors get ": strerror" appended by rpict
        assert want == got or want.startswith(got + ": "), (argv, want, got)


@pytest.fixture()
def tmp(tmp_path, monkeypatch):
    """A work folder with a view file, a .cal file and a modifier list; the
    tests' current directory (our parse and real rpict see the same files)."""
    (tmp_path / "v.vf").write_text("rpict -vta -vp 1 2 3 -vd 0 0 -2 -vu 0 1 0 -vh 170 -vv 160\n")
    (tmp_path / "pic.hdr").write_text("#?RADIANCE\nVIEW= -vtl -vp 4 5 6 -vh 10 -vv 20\nFORMAT=32-bit_rle_rgbe\n\n")
    (tmp_path / "x.cal").write_text("x = 1;\n")
    (tmp_path / "mods.txt").write_text("red green\nblue\n")
    (tmp_path / "opts.txt").write_text("-ab 3\n-av .1 .2 .3\t-lr -10 -vth\n")
    (tmp_path / "quoted.txt").write_text('-x 4\n-y "4"\n')
    (tmp_path / "single.txt").write_text("-vh '30'\n")
    (tmp_path / "nested.txt").write_text("-aa .3 @opts.txt -ad 99\n")
    (tmp_path / "empty.txt").write_text("")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("RAYPATH", env()["RAYPATH"])
    return tmp_path


# ---------------------------------------------------------------------------
# -defaults, option by option

STD = ".64 .33 .29 .6 .15 .06 .3333 .3333"

CASES = [
    "",
    "-ab 2 -aa .1 -vth -vh 180 -x 100",
    "-bv- -dv- -i -u+",
    "-av .1 .2 .3",
    "-lr -10",
    "-lr 0 -lw 1e-5",
    "-pXYZ",
    "-pXYZ -pRGB",
    "-pc .7 .3 .2 .7 .1 .05 .31 .32",
    "-pc .640001 .33335 .29 .6 .15 .06 .3333 .33333",  # near std -> -pRGB
    f"-pXYZ -pc {STD}",
    "-pc 1 0 0 1 0 0 .3333 .3333",  # XYZ by chromaticities: printed as -pc
    "-pc 1 1 0 1 0 0 .3333 .3333",
    "-pc .70001 .3 .2 .7 .1 .05 .33335 .3",  # float rounding of %.4f
    "-cs 5 -cw 400 700",
    "-cs 100 -cw 400.5 700.5",
    "-cs 4",
    "-cs 2",
    "-cw 350 800",
    "-w-",
    "-w -w",
    "-w0 -w1 -w",
    "-i -i -i",
    "-u1 -bv0 -dv+ -i1",
    "-u0 -bv1 -dv0 -i0",
    "-u -bv -dv -w",
    "-dv-xyz -w0abc -i1q",
    "-ap foo",
    "-ap foo 10",
    "-ap foo 10 20",
    "-ab 0 -ap f 10",
    "-ap f 10 -ab 0",
    "-ab 3 -ap f",
    "-am 1.25",
    "-am 2 -am .05",
    "-x 99999999999 -y -13",
    "-ad -99999999999999999999 -as +7",
    "-aa 1e999",
    "-dt .5e-3 -dc 5. -dj +.5 -ds 1E2",
    "-vf v.vf",
    "-vf pic.hdr",
    "-vf v.vf -vh 20",
    "-vtq",
    "-vd 0 2 0",
    "-vp 1 2 3 -vu 0 1 0 -vv 30 -vo 1 -va 10 -vs .5 -vl -.5",
    "-vtc -vtl -vts -vta -vth",
    "-me 1e-3 2 3",
    "-ma .1 .2 .3 -mg .5 -ms 2",
    "-me 123456789 0.0000001 -1",
    "-av 0.0000005 1e-7 3.4e38",
    "-e foo.err",
    "-e a=1",
    "-e b:2",
    "-f x.cal",
    "-ai m -ae n -aI mods.txt",
    "-aE mods.txt -ai z",
    "-af file.amb",
    "-af @notexpanded",
    "-o x.hdr -z y.zbf -r z.hdr -ro w.hdr -S 2 -t 5",
    "-PP pf -P pg",
    "-ps 2 -pt .1 -pj 0 -pa 0 -pm .5 -pd .1",
    "-dt 0 -dc 1 -dj .7 -ds .1 -dr 3 -dp 1024",
    "-ss 0 -st .5",
    "-aw 5 -ar 128 -ad 2048 -as 256",
    "-t 3",
    "-x 5 -defaults -y 6",
    "-help -x 5",
    "-x 5 -version",
]


@pytest.mark.parametrize("case", CASES)
def test_defaults_match_real(case, tmp):
    words = case.split()
    if "-version" in words or words[:1] == ["-help"]:
        # -version prints the version; -help is -defaults
        rc, out, _ = real(words, tmp)
        o, v, _ = parse_args(words)
        if "-version" in words:
            assert o.action == "version" and out.startswith("RADIANCE")
        else:
            assert o.action == "defaults" and defaults_text(o, v, accelerad=False) == out
        return
    check_same(words, tmp)


def test_defaults_exact_bytes(tmp):
    """print_defaults writes rpict's bytes, then the Accelerad block."""
    rc, out, _ = real(["-ab", "2", "-vth", "-defaults"], tmp)
    o, v, _ = parse_args(["-ab", "2", "-vth", "-defaults"])
    buf = io.StringIO()
    print_defaults(o, v, buf)
    text = buf.getvalue()
    assert text.startswith(out)
    tail = text[len(out):].splitlines()
    assert tail[0].startswith("#")
    assert {ln.split()[0].rstrip("+-") for ln in tail[1:] if not ln.startswith("#")} == {
        "-g", "-al", "-ag", "-az", "-ac", "-an", "-at", "-ax", "-au"}


BAD = [
    "-x", "-x abc", "-x 1.5", "-x 10abc", "-y", "-ab 2.5", "-aa 1e", "-aa .", "-aa inf",
    "-bogus", "-dvy", "-dvt", "-dvn", "-dvF", "-wn", "-wy", "-I", "-I+", "-ix", "-ux",
    "-pRGBx", "-pXY", "-p", "-pq 1", "-pc 1 2", "-pc 0 0 0 0 0 0 0 0", "-pc .6 .3 .6 .3 .1 .1 .3 .3",
    "-am 0", "-am", "-am -1", "-amx 1", "-ap foo 20 10", "-ap foo 0", "-apx foo",
    "-vh", "-vp 1 2", "-vtvv", "-vt", "-vz 1", "-v", "-vf", "-vf nofile", "-vfx v.vf", "-vf empty.txt",
    "-o é.hdr", "-o \x01", "-ab", "-abc 1", "-av 1 2", "-me 1 x 3", "-cw 400", "-cs 1.5",
    "-f nofile.cal", "-f", "-aI nofile.txt", "-aE nofile.txt", "-rox f", "-Px f", "-S x", "-t 1.5", "@nofile", "@", "-x 4 @nofile", "-dvfoo",
    "-", "-pc .64 .33 .29 .6 .15 .06 .3333 0",
]


@pytest.mark.parametrize("case", BAD, ids=repr)
def test_bad_options_like_real(case, tmp):
    words = case.split() if case not in ("-o \x01",) else ["-o", "\x01"]
    rc, _, _ = real([*words, "-defaults"], tmp)
    assert rc != 0, "real rpict accepts this: not a bad case"
    check_same(words, tmp)


@pytest.mark.parametrize("case", ["-o", "-e", "-ai", "-aI", "-af", "-r", "-ro", "-ap", "-x", "-vf",
                                  "-av 1 2", "-S", "-P", "-PP", "-z", "-cw 400", "-pc 1 2 3"])
def test_missing_value_at_the_end(case, tmp):
    """A value missing at the very end (with -defaults after it, string
    options would take "-defaults" as their value, as rpict does)."""
    words = case.split()
    rc, _, err = real(words, tmp)
    assert rc != 0
    with pytest.raises(UsageError) as ei:
        parse_args(words)
    assert real_error(err) == f"{ei.value.severity} - {ei.value.message}"


def test_string_values_swallow_the_next_word(tmp):
    o, _, _ = parse_args(["-o", "-defaults"])
    assert o.o == "-defaults" and o.action is None


def test_quotes_are_not_special_in_atfiles(tmp):
    """Radiance's wordfile does not strip quotes: '-y "4"' is an error."""
    check_same(["@quoted.txt"], tmp)
    check_same(["@single.txt"], tmp)
    with pytest.raises(UsageError, match="command line error at '-y'"):
        parse_args(["@quoted.txt", "-defaults"])


def test_atfile_expansion(tmp):
    for words in (["@opts.txt"], ["-x", "5", "@nested.txt", "-y", "7"], ["@empty.txt", "-ab", "1"],
                  ["@opts.txt", "@opts.txt", "-ab", "4"]):
        check_same(words, tmp)


def test_env_expansion(tmp, monkeypatch):
    extra = {"RPOPTS": "-ab 2 -vtl\t-vh 20", "RPEMPTY": "", "RPNEST": "@opts.txt -x 9"}
    for k, val in extra.items():
        monkeypatch.setenv(k, val)
    for words in (["$RPOPTS"], ["$RPEMPTY", "-x", "3"], ["-x", "4", "$RPEMPTY"], ["$RPNEST"],
                  ["-af", "$RPOPTS"], ["$RPUNSET_NOT_THERE"]):
        check_same(words, tmp, extra)


def test_octree_position(tmp):
    o, v, oct_ = parse_args(["-x", "4", "scene.oct"])
    assert oct_ == "scene.oct" and o.x == 4 and o.args[o.noptargs:] == ["scene.oct"]
    o, v, oct_ = parse_args(["-x", "4"])
    assert oct_ is None
    o, v, oct_ = parse_args([])
    assert oct_ is None and v.is_set  # setview was called
    # the octree may come from an expansion
    (tmp / "rest.txt").write_text("-y 3 scene.oct\n")
    o, v, oct_ = parse_args(["-x", "4", "@rest.txt"])
    assert (o.x, o.y, oct_) == (4, 3, "scene.oct")


# errors after the option loop: real rpict stops before reading the octree
AFTER = [
    ["-x", "4", "foo.oct", "-y", "4"],
    ["", "foo.oct"],
    ["-S", "1", "-x", "2"],
    ["-vh", "180"],
    ["-vth", "-vh", "181"],
    ["-vd", "0", "0", "1"],
    ["-vo", "2", "-va", "1"],
    ["-cs", "2"],
    ["-cw", "400", "420"],
    ["-P", "pf", "-r", "x", "foo.oct"],
    ["-P", "pf", "foo.oct"],
    ["-PP", "pf", "-S", "1", "-r", "x.hdr", "foo.oct"],
]


@pytest.mark.parametrize("words", AFTER, ids=" ".join)
def test_errors_after_options(words, tmp):
    rc, _, err = real(words, tmp)
    assert rc != 0
    with pytest.raises(UsageError) as ei:
        parse_args(words)
    assert real_error(err) == f"{ei.value.severity} - {ei.value.message}"


def test_errors_go_to_the_error_file(tmp):
    """With -e file, rpict's errors after the option loop go to that file."""
    words = ["-e", "err.log", "-x", "4", "foo.oct", "-y", "4"]
    rc, _, err = real(words, tmp)
    assert rc != 0 and err == ""
    logged = (tmp / "err.log").read_text()
    with pytest.raises(UsageError) as ei:
        parse_args(words)
    assert f"rpict: fatal - {ei.value.message}\n" in logged


# ---------------------------------------------------------------------------
# header line


def real_header_line(words: list[str], cwd, extra_env=None) -> str:
    rc, out, err = real([*words, "-x", "2", "-y", "2", "-ps", "1", "-w-", str(ROOM)], cwd, extra_env)
    assert rc == 0, err
    lines = out.split("\n")
    assert lines[0] == "#?RADIANCE"
    return next(ln for ln in lines if ln.startswith("rpict"))


def test_header_line_like_real(tmp, monkeypatch):
    monkeypatch.setenv("RPV", "-vh 30 -vv 30")
    extra = {"RPV": "-vh 30 -vv 30"}
    for words in (
        [],
        ["-af", "my amb.amb", "-ai", "it's", "-ai", 'say"hi"', "-ai", "'", "-ai", "x'", "-ai", '"q'],
        ["@opts.txt", "$RPV", "-ab", "0"],
        ["-vf", "v.vf", "-vta", "-e", "y = 2;"],
        ["-ai", "tab\there", "-ai", "a b c"],
    ):
        want = real_header_line(words, tmp, extra)
        got = header_args([*words, "-x", "2", "-y", "2", "-ps", "1", "-w-", str(ROOM)])
        assert got == want


def test_fputword():
    assert fputword("") == '""'
    assert fputword("a b") == '"a b"'
    assert fputword("it's") == '"it\'s"'
    assert fputword("'") == "'" and fputword("x'") == "x'"


# ---------------------------------------------------------------------------
# unhonoured options


def test_unhonoured_once_in_order():
    o, _, _ = parse_args(["-ab", "2", "-x", "5", "-ab", "3", "-vp", "1", "2", "3", "-i", "-i", "-e", "a=1",
                          "-ac", "10"])
    assert unhonoured(o, {"-x", "vp"}) == ["-ab", "-i", "-e_expr", "-ac"]
    buf = io.StringIO()
    bad = warn_unhonoured(o, {"-x", "-vp"}, buf)
    lines = buf.getvalue().splitlines()
    assert len(lines) == len(bad) == 4
    assert lines[0] == "rpict-gpu: warning - option -ab is not yet honoured (ignored)"
    o, _, _ = parse_args(["-w-", "-ab", "2"])
    buf = io.StringIO()
    assert warn_unhonoured(o, set(), buf) == ["-w", "-ab"] and buf.getvalue() == ""
    o, _, _ = parse_args([])
    assert unhonoured(o, set()) == []


# ---------------------------------------------------------------------------
# Accelerad options (no oracle binary: Accelerad's source is the reference)


def test_accelerad_options():
    o, _, _ = parse_args([])
    # Accelerad renderopts.c: use_optix=1, optix_amb_scale=0, optix_amb_fill=-1,
    # optix_amb_grid_size=0, seeds 16, kmeans clusters 4096, iterations 100,
    # threshold .05, error weight 1
    assert (o.g, o.al, o.ag, o.az, o.ay, o.ac, o.an, o.at, o.ax) == (True, 0, -1, 0, 16, 4096, 100, 0.05, 1.0)
    o, _, _ = parse_args("-g- -al 4 -ag 3 -az 8 -ay 2 -ac 100 -an 5 -at .1 -ax 2 -gv 1 -n 4".split())
    assert (o.g, o.al, o.ag, o.az, o.ay, o.ac, o.an, o.at, o.ax, o.gv, o.n) == (
        False, 4, 3, 8, 2, 100, 5, 0.1, 2.0, 1, 4)
    assert set(o.explicit) >= ACCELERAD_OPTIONS
    o, v, _ = parse_args(["-g", "-defaults"])
    text = defaults_text(o, v)
    assert "-g-\t\t\t\t# GPU acceleration off\n" in text
    assert "-ac 4096     \t\t\t# ambient k-means clusters (GPU only)\n" in text
    o, _, _ = parse_args(["-g", "0"])  # deprecated stack size form
    assert o.g is False and o.warnings
    with pytest.raises(UsageError, match="must be positive"):
        parse_args(["-ac", "0"])
    with pytest.raises(UsageError, match="command line error at '-ac'"):
        parse_args(["-ac", "x"])


def test_options_fields():
    o, v, oct_ = parse_args(["-pXYZ", "-ap", "g.pm", "50", "-e", "err.log", "-ro", "out.hdr",
                             "-ai", "a", "-ae", "b", "-ae", "c", "-cs", "6", "-cw", "700", "400", "s.oct"])
    assert o.out_prims == "XYZ" and o.primaries[0] == 1.0
    assert o.ap == [("g.pm", 50, 50)] and o.ab == 1
    assert o.e == "err.log" and o.o == o.r == "out.hdr"
    assert o.ambincl == 0 and o.amblist == ["b", "c"]  # switching to exclude resets the list
    assert o.wavelengths == (400.0, 700.0) and o.cs == 6
    assert oct_ == "s.oct"
    assert isinstance(RenderOptions().amblist, list)


# ---------------------------------------------------------------------------
# property: random permutations of valid option sets


def _num(draw, kind):
    if kind == "i":
        return str(draw(st.integers(-2000, 100000)))
    x = draw(st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False))
    fmt = draw(st.sampled_from(["%r", "%.3g", "%.2e", "%f", "%.0f", "%.7f"]))
    return (repr(x) if fmt == "%r" else fmt % x)


_INTOPTS = "-x -y -ps -t -dr -dp -aw -ab -ar -ad -as -lr -S".split()
_FLTOPTS = "-pa -pj -pt -pm -pd -dt -dc -dj -ds -ss -st -aa -mg -ms -lw -vh -vv -vo -va -vs -vl".split()
_TRIPLES = "-av -me -ma -vp -vd -vu".split()
_BOOLS = "-w -i -u -bv -dv".split()


@st.composite
def option_group(draw):
    k = draw(st.integers(0, 10))
    if k == 0:
        return [draw(st.sampled_from(_INTOPTS)), _num(draw, "i")]
    if k == 1:
        return [draw(st.sampled_from(_FLTOPTS)), _num(draw, "f")]
    if k == 2:
        return [draw(st.sampled_from(_TRIPLES))] + [_num(draw, "f") for _ in range(3)]
    if k == 3:
        return [draw(st.sampled_from(_BOOLS)) + draw(st.sampled_from(["", "+", "-", "0", "1"]))]
    if k == 4:
        return ["-vt" + draw(st.sampled_from("vlchas"))]
    if k == 5:
        return [draw(st.sampled_from(["-pRGB", "-pXYZ"]))]
    if k == 6:
        prims = draw(st.sampled_from([STD, ".7 .3 .2 .7 .1 .05 .31 .32", "1 0 0 1 0 0 .333 .333"]))
        return ["-pc", *prims.split()]
    if k == 7:
        n = draw(st.integers(0, 2))
        return ["-ap", "g.pm", *["20", "40"][:n]]
    if k == 8:
        return ["-am", "%.2f" % draw(st.floats(0.01, 100))]
    if k == 9:
        if draw(st.booleans()):
            return ["-e", draw(st.sampled_from(["q=1;", "f(x):x;"]))]
        # (-e errfile is left out: rpict sends its later errors to that file)
        return [draw(st.sampled_from(["-af", "-ai", "-ae", "-o", "-z"])),
                draw(st.sampled_from(["a.amb", "m1", "x.hdr", "e.log"]))]
    return ["-cs", str(draw(st.integers(3, 30))), "-cw", _num(draw, "f"), _num(draw, "f")]


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(option_group(), min_size=1, max_size=12), st.randoms(use_true_random=False))
def test_random_permutations_like_real(tmp, groups, rnd):
    rnd.shuffle(groups)
    words = [w for g in groups for w in g]
    check_same(words, tmp)


_JUNK = ["abc", "1.5", "", "1e", "-", "+", ".5.", "0x10", "1e5", " 7", "7 ", "7\t", "nan", "inf",
         "-.5", "+.e1", "1e+3", "1e 3", ".", "5.", "-0", "\t", "-x", "é"]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(option_group(), min_size=1, max_size=6), st.data())
def test_corrupted_values_like_real(tmp, groups, data):
    """One word of a valid command line replaced by junk: rpict accepts it
    or not, and we do the same (badarg's isintd/isfltd/string checks)."""
    words = [w for g in groups for w in g]
    k = data.draw(st.integers(0, len(words) - 1))
    words[k] = data.draw(st.sampled_from(_JUNK))
    check_same(words, tmp)

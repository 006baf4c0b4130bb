"""radparse.view against the real Radiance (vwrays, rpict, oconv).

Every expected number comes from a Radiance program: vwrays for rays and
resolutions, rpict for picture sizes and VIEW= header lines.
"""

from __future__ import annotations

import re
import shlex
import subprocess
from pathlib import Path

import numpy as np
import pytest

from radiance_tools import BIN, SCENES, env, run
from radparse.errors import RadError
from radparse.view import (
    View,
    isview,
    normaspect,
    parse_view_option,
    pixel_centres,
    setview,
    sscanview,
    view_string,
    viewaspect,
    viewfile,
    viewopt,
    viewray,
)



# ---------------------------------------------------------------------------
# helpers


def rad(cmd: list, cwd=None, input: bytes | None = None) -> subprocess.CompletedProcess:
    """Run a Radiance program; return the completed process (no check)."""
    cmd = [str(BIN / cmd[0])] + [str(c) for c in cmd[1:]]
    return subprocess.run(cmd, cwd=cwd, input=input, capture_output=True, env=env())


def parse_opts(opts: str) -> View:
    """Our command-line parsing of a string of view options."""
    args = shlex.split(opts)
    view = View()
    i = 0
    while i < len(args):
        n = parse_view_option(args, i, view)
        assert n > 0, args[i]
        i += n
    return view


def vwrays_rays(args: list, x: int, y: int) -> np.ndarray:
    """vwrays -fd output as (y, x, 6): origin, direction*rmax (0 if invalid)."""
    out = run(["vwrays", "-fd", "-x", x, "-y", y, "-pa", 0] + list(args))
    a = np.frombuffer(out, dtype=np.float64)
    assert a.size == x * y * 6
    return a.reshape(y, x, 6)


def vwrays_picture_rays(picture: Path) -> np.ndarray:
    out = run(["vwrays", "-fd", picture])
    return np.frombuffer(out, dtype=np.float64).reshape(-1, 6)


def our_rays(view: View, x: int, y: int) -> np.ndarray:
    """Our viewray over the pixel centres, in vwrays' form."""
    px, py = pixel_centres(x, y)
    org, dirs, rmax = viewray(view, px, py)
    d = np.where((rmax > 1e-6)[..., None], dirs * rmax[..., None], dirs)
    return np.concatenate([org, d], axis=-1)


def assert_rays(ours: np.ndarray, theirs: np.ndarray):
    np.testing.assert_allclose(ours.reshape(theirs.shape), theirs, rtol=1e-9, atol=1e-9)


@pytest.fixture(scope="module")
def octree(tmp_path_factory) -> Path:
    """A trivial scene made with the real oconv."""
    d = tmp_path_factory.mktemp("viewscene")
    (d / "s.rad").write_text("void light l 0 0 3 1 1 1\nl sphere s 0 0 4 0 5 0 1\n")
    (d / "s.oct").write_bytes(run(["oconv", "s.rad"], cwd=d))
    return d / "s.oct"


def rpict(octree: Path, args: list) -> bytes:
    return run(["rpict", "-ab", 0, "-ps", 8] + list(args) + [octree], cwd=octree.parent)


def header_and_size(pic: bytes) -> tuple[list[str], int, int]:
    head, _, rest = pic.partition(b"\n\n")
    res = rest.split(b"\n", 1)[0].decode()
    m = re.fullmatch(r"-Y\s+(\d+)\s+\+X\s+(\d+)", res)
    assert m, res
    return head.decode("latin-1").split("\n"), int(m.group(2)), int(m.group(1))


# ---------------------------------------------------------------------------
# viewray against vwrays

VIEWS = [
    "",
    "-vtv -vp 1 2 3 -vd 1 -2 0.5 -vu 0.2 0.1 1 -vh 60 -vv 40",
    "-vtv -vd 0 3 0 -vh 30 -vv 50 -vs 0.3 -vl -0.2 -vo 1.5 -va 20",
    "-vtv -vu 0 0.3 1 -vd 1e-3 0.5 0.2 -vh 170 -vv 10",
    "-vtl -vp 1 1 1 -vd -1 -1 -1 -vu 0 1 0 -vh 4 -vv 2.5 -vo 0.5 -va 7 -vs -0.25 -vl 0.1",
    "-vtl -vd 0 0 -2 -vu 0 1 0 -vh 10 -vv 10",
    "-vtc -vh 270 -vv 60 -vd 1 1 0 -vu 0 0 -1 -vo 0.1 -va 9",
    "-vtc -vh 360 -vv 90 -vl 0.2",
    "-vth -vh 180 -vv 180 -vd 0 0 1 -vu 0 1 0",
    "-vth -vh 150 -vv 120 -vs 0.2 -vl 0.1 -va 3 -vo 1",
    "-vta -vh 180 -vv 180 -vd 0 0 -1 -vu 1 0 0",
    "-vta -vh 360 -vv 360 -vs 0.1",
    "-vta -vh 200 -vv 120 -vo 0.2 -va 5 -vp 5 -5 1",
    "-vts -vh 300 -vv 200 -vd 0 -1 0.3 -vu 0.5 0 1",
    "-vts -vh 120 -vv 90 -vs -0.3 -vl 0.4 -va 2",
    # later options win; -vd resets the view distance
    "-vth -vtv -vh 20 -vh 70 -vd 0 0 5 -vu 0 1 0 -vd 1 0 0 -vu 0 0 1",
]


@pytest.mark.parametrize("opts", VIEWS)
def test_viewray_matches_vwrays(opts):
    x, y = 17, 13
    view = parse_opts(opts)
    setview(view)
    assert_rays(our_rays(view, x, y), vwrays_rays(shlex.split(opts), x, y))


def test_viewray_scalar_and_shapes():
    view = parse_opts("-vta -vh 180 -vv 180")
    org, d, rmax = viewray(view, 0.5, 0.5)  # the centre: the d <= FTINY case
    assert org.shape == (3,) and d.shape == (3,) and rmax.shape == ()
    their = vwrays_rays(["-vta", "-vh", 180, "-vv", 180], 1, 1)
    np.testing.assert_allclose(d, their[0, 0, 3:], atol=1e-12)
    view = parse_opts("-vta -vh 360 -vv 360")
    org, d, rmax = viewray(view, 0.0, 0.0)  # a corner: outside the circle
    assert rmax == -1 and not d.any() and not org.any()
    assert not vwrays_rays(["-vta", "-vh", 360, "-vv", 360, "-vs", 0.49, "-vl", 0.49], 1, 1).any()


def test_sscanview_same_as_options():
    for opts in VIEWS:
        a, b = parse_opts(opts), View()
        n = sscanview(b, "rvu " + opts + " -x 10 -y 20")
        assert a == b
        assert n == len([w for w in opts.split() if w.startswith("-v")])


# ---------------------------------------------------------------------------
# resolution: normaspect against rpict and vwrays -d

ASPECT_CASES = [
    ("-vh 50 -vv 32", 40, 40, 1.0),
    ("-vh 32 -vv 50", 40, 40, 1.0),
    ("-vta -vh 180 -vv 175", 40, 40, 1.0),
    ("-vth -vh 100 -vv 180", 40, 40, 1.0),
    ("-vtl -vh 3 -vv 1", 40, 30, 1.0),
    ("-vtc -vh 360 -vv 60", 40, 40, 1.0),
    ("-vts -vh 200 -vv 100", 33, 41, 1.0),
    ("-vh 45 -vv 45", 40, 20, 1.0),
    ("-vh 60 -vv 40", 40, 40, 0.5),
    ("-vh 60 -vv 40", 40, 40, 2.0),
    ("-vh 60 -vv 40", 37, 23, 0.0),
]


def _expected_size(opts, x, y, pa):
    view = parse_opts(opts)
    setview(view)
    return normaspect(viewaspect(view), pa, x, y)


@pytest.mark.parametrize("opts,x,y,pa", ASPECT_CASES)
def test_normaspect_matches_rpict(octree, opts, x, y, pa):
    npa, nx, ny = _expected_size(opts, x, y, pa)
    pic = rpict(octree, shlex.split(opts) + ["-x", x, "-y", y, "-pa", pa])
    head, px, py = header_and_size(pic)
    assert (px, py) == (nx, ny)
    asp = [h for h in head if h.startswith("PIXASPECT=")]
    if 0.99 <= npa <= 1.01:
        assert not asp
    else:  # rpict writes the pixel aspect it used
        assert float(asp[0].split("=")[1]) == pytest.approx(npa, rel=1e-5)


@pytest.mark.parametrize("opts,x,y,pa", ASPECT_CASES)
def test_normaspect_matches_vwrays(opts, x, y, pa):
    _, nx, ny = _expected_size(opts, x, y, pa)
    out = run(["vwrays", "-d", "-x", x, "-y", y, "-pa", pa] + shlex.split(opts)).decode()
    m = re.match(r"-x (\d+) -y (\d+)", out)
    assert (int(m.group(1)), int(m.group(2))) == (nx, ny)


# ---------------------------------------------------------------------------
# VIEW= strings and view files

ODD_VIEWS = [
    "-vp 0.123456789 1e-7 -3.14159265358979 -vd 0 2.123456789 0.1 -vu 0.1 0.2 1.123456789 "
    "-vh 45.123456789 -vv 30.5555555 -vs 0.1234567 -vl -0.0123456789 -vo 0.0123456789 -va 1234.56789",
    "-vtl -vp 1e6 -2.5e-5 0 -vd -3 0 0 -vh 1000.5 -vv 0.001",
    "-vta -vh 180 -vv 180 -vd 0 0 -1 -vu 0 1 0",
    "-vts -vh 123.456 -vv 98.7654321 -vd 1 1 1",
]


@pytest.mark.parametrize("opts", ODD_VIEWS)
def test_view_string_as_rpict_writes_it(octree, opts):
    view = parse_opts(opts)
    setview(view)
    head, _, _ = header_and_size(rpict(octree, shlex.split(opts) + ["-x", 8, "-y", 8]))
    theirs = [h for h in head if h.startswith("VIEW=")]
    assert theirs == [view_string(view)]


@pytest.mark.parametrize("opts", ODD_VIEWS + VIEWS[1:6])
def test_view_string_read_back_by_vwrays(tmp_path, opts):
    view = parse_opts(opts)
    setview(view)
    f = tmp_path / "our.vf"
    f.write_text(view_string(view) + "\n")
    back = View()
    assert viewfile(str(f), back) == 1
    setview(back)
    x, y = 9, 7
    assert_rays(our_rays(back, x, y), vwrays_rays(["-vf", f], x, y))
    # and the round trip keeps the view, to the printed precision (%.5g)
    ours, orig = our_rays(back, x, y), our_rays(view, x, y)
    np.testing.assert_allclose(ours, orig, rtol=1e-4, atol=1e-4 * max(1.0, np.abs(orig).max()))


def test_viewopt_read_back_by_vwrays(tmp_path):
    for opts in VIEWS:
        view = parse_opts(opts)
        setview(view)
        s = viewopt(view)
        if not s:  # the default view has nothing to say
            assert opts == ""
            continue
        f = tmp_path / "min.vf"
        f.write_text("VIEW=" + s + "\n")
        back = View()
        viewfile(str(f), back)
        assert_rays(our_rays(back, 5, 4), vwrays_rays(["-vf", f], 5, 4))


@pytest.mark.parametrize("opts", ["-vtv -vh 30 -vv 20 -vp 1 2 3", "-vta -vh 180 -vv 180 -vs 0.1", "-vtl -vh 2 -vv 3"])
def test_picture_header_as_view_file(octree, tmp_path, opts):
    pic = tmp_path / "p.hdr"
    pic.write_bytes(rpict(octree, shlex.split(opts) + ["-x", 12, "-y", 12]))
    _, x, y = header_and_size(pic.read_bytes())
    view = View()
    assert viewfile(str(pic), view) == 2  # the rpict command line and VIEW=
    setview(view)
    theirs = vwrays_picture_rays(pic)
    assert theirs.shape[0] == x * y
    assert_rays(our_rays(view, x, y), theirs)


def _scene_view_files():
    return sorted(p for p in SCENES.rglob("*") if p.suffix in (".vf", ".vp"))


def test_every_scene_view_file():
    files = _scene_view_files()
    assert files
    for f in files:
        view = View()
        assert viewfile(str(f), view) >= 1, f
        proc = rad(["vwrays", "-fd", "-x", 6, "-y", 5, "-pa", 0, "-vf", f])
        try:
            setview(view)
        except RadError as e:  # then Radiance refuses it too, for the same reason
            assert proc.returncode != 0 and e.message in proc.stderr.decode(), f
            continue
        assert proc.returncode == 0, (f, proc.stderr)
        theirs = np.frombuffer(proc.stdout, dtype=np.float64).reshape(5, 6, 6)
        assert_rays(our_rays(view, 6, 5), theirs)


HEADER_CASES = {
    # which lines count as views (isview) and how sscanview walks words
    "paths": "/usr/local/bin/rpict -vh 20 -vv 30\nrvu -vp 1 2 3\n",
    "prefix": "rvux -vh 10\nrviewer -vv 12\nVIEW=-vh 33\n",
    "notview": "myprog -vh 40\n  VIEW= -vh 5\nrxpiece -vs 0.2\noconv -vv 70\n",
    "blank": "VIEW= -vh 25\n\nVIEW= -vh 80\n",
    "crlf": "VIEW= -vtv -vh 25\r\nrpict -vl 0.1\r\n\r\nVIEW= -vh 80\r\n",
    "mixed": "rpict -x 100 -vf foo.vf -vtc -y 20 -vh 300 -av .1 .1 .1 -vv 40\n",
    "noeol": "#?RADIANCE\nVIEW= -vta -vh 190 -vv 150",
}


@pytest.mark.parametrize("name", sorted(HEADER_CASES))
def test_header_lines_like_vwrays(tmp_path, name):
    f = tmp_path / "h.vf"
    f.write_bytes(HEADER_CASES[name].encode())
    view = View()
    n = viewfile(str(f), view)
    proc = rad(["vwrays", "-fd", "-x", 5, "-y", 4, "-pa", 0, "-vf", f])
    if n == 0:
        assert proc.returncode != 0 and b"no view" in proc.stderr
        return
    assert proc.returncode == 0, proc.stderr
    setview(view)
    assert_rays(our_rays(view, 5, 4), np.frombuffer(proc.stdout, dtype=np.float64).reshape(4, 5, 6))


LENIENT_LINES = [
    "VIEW= -vp 1 2 -vh 30",  # -vp short of numbers: skipped, -vh still read
    "VIEW= -vtv -vh 30x -vv 20",
    "VIEW= -vt -vh 30 -vd 1 0 0",
    "VIEW= -vh -vv 20 -vs 0.1",
    "VIEW= -vu 0 1 z -vh 100 -vv 1e1",
]


@pytest.mark.parametrize("line", LENIENT_LINES)
def test_sscanview_skips_like_radiance(tmp_path, line, capsys):
    f = tmp_path / "bad.vf"
    f.write_text(line + "\n")
    view = View()
    sscanview(view, line)  # Radiance's lenient walk
    setview(view)
    assert_rays(our_rays(view, 5, 4), vwrays_rays(["-vf", f], 5, 4))
    # viewfile walks the same way, and warns of each option it skips, with file:line
    from_file = View()
    viewfile(str(f), from_file)
    setview(from_file)
    assert_rays(our_rays(from_file, 5, 4), vwrays_rays(["-vf", f], 5, 4))
    err = capsys.readouterr().err
    assert all(ln.startswith(f"rpict-gpu: warning - {f}:1: bad view option '") for ln in err.splitlines()), err


def test_isview_names():
    assert isview("VIEW= -vtv")
    assert isview("/a/b/rpiece -vh 2")
    assert isview("rpict-gpu -vh 2")  # prefix match, as strncmp
    assert isview("mytool -vh 2", progname="/usr/bin/mytool")
    assert not isview(" VIEW= -vtv")
    assert not isview("oconv x.rad")


# ---------------------------------------------------------------------------
# errors: Radiance refuses these too


def test_missing_view_file(octree, tmp_path):
    missing = tmp_path / "nope.vf"
    with pytest.raises(RadError, match="cannot open view file"):
        viewfile(str(missing), View())
    with pytest.raises(RadError, match="cannot open view file"):
        parse_view_option(["-vf", str(missing)], 0, View())
    proc = rad(["rpict", "-vf", missing, octree])
    assert proc.returncode != 0 and b"cannot open view file" in proc.stderr


def test_view_file_without_view(octree, tmp_path):
    f = tmp_path / "empty.vf"
    f.write_text("# nothing here\n-vh 30\n")
    assert viewfile(str(f), View()) == 0
    with pytest.raises(RadError, match="bad view file"):
        parse_view_option(["-vf", str(f)], 0, View())
    proc = rad(["rpict", "-vf", f, octree])
    assert proc.returncode != 0 and b"bad view file" in proc.stderr


def test_binary_file_is_no_view(tmp_path):
    f = tmp_path / "bin.vf"
    f.write_bytes(b"\x01\x02VIEW= -vh 30\n")
    assert viewfile(str(f), View()) == 0
    assert rad(["vwrays", "-vf", f, "-x", 2, "-y", 2]).returncode != 0


@pytest.mark.parametrize(
    "args",
    [["-vh", "abc"], ["-vp", "1", "2"], ["-vd", "1", "x", "0"], ["-vt"], ["-vtvv"], ["-vq", "1"], ["-vhx", "3"], ["-vf"]],
)
def test_bad_view_options(octree, args):
    with pytest.raises(RadError, match="command line error at") as ei:
        parse_view_option(args, 0, View())
    assert args[0] in str(ei.value)
    proc = rad(["rpict", "-x", 4, "-y", 4] + args + [octree])
    assert proc.returncode != 0


ILLEGAL = [
    "-vtv -vh 200",
    "-vtv -vv 180",
    "-vth -vh 181",
    "-vtc -vh 400",
    "-vts -vv 360",
    "-vta -vh 0",
    "-vtx",
    "-vd 0 0 0",
    "-vu 0 0 0",
    "-vd 0 0 1",
    "-vo 2 -va 1",
    "-vo -1",
]


@pytest.mark.parametrize("opts", ILLEGAL)
def test_illegal_views(octree, opts):
    view = parse_opts(opts)
    with pytest.raises(RadError) as ei:
        setview(view)
    for tool in (["vwrays", "-x", 2, "-y", 2], ["rpict", "-x", 4, "-y", 4]):
        proc = rad(tool + shlex.split(opts) + ([octree] if tool[0] == "rpict" else []))
        assert proc.returncode != 0
        assert ei.value.message in proc.stderr.decode(), (tool, proc.stderr)


def test_view_option_consumption():
    args = ["-vtc", "-vp", "1", "2", "3", "-vh", "90", "-x", "5", "-vl", "0.5"]
    view = View()
    assert parse_view_option(args, 0, view) == 1
    assert parse_view_option(args, 1, view) == 4
    assert parse_view_option(args, 5, view) == 2
    assert parse_view_option(args, 7, view) == 0
    assert parse_view_option(args, 9, view) == 2
    assert parse_view_option(args, 11, view) == 0
    assert (view.type, view.vp, view.horiz, view.voff) == ("c", (1.0, 2.0, 3.0), 90.0, 0.5)

"""The rpict-gpu command as users run it: its pictures read by the real
Radiance tools, bad input refused in one line, files never clobbered."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import radcompare
from radiance_tools import run
from rpict_gpu.picture import read_picture

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CMD = [sys.executable, "-m", "rpict_gpu"]


def rpict_gpu(args, cwd=EXAMPLES, input=None):
    return subprocess.run([*CMD, *args], cwd=cwd, input=input, capture_output=True)


@pytest.fixture(scope="module")
def picture(tmp_path_factory):
    """The example room at a small size, from stdout."""
    p = rpict_gpu(["-x", "48", "-y", "48", "-vf", "room.vf", "room.oct"])
    assert p.returncode == 0, p.stderr.decode()
    path = tmp_path_factory.mktemp("pic") / "room.hdr"
    path.write_bytes(p.stdout)
    return path


def test_header_and_tools(picture, tmp_path):
    info = run(["getinfo", str(picture)]).decode()
    assert "oconv -f room.rad" in info and "rpict-gpu -x 48 -y 48 -vf room.vf" in info
    assert "VIEW= -vtv -vp 2 0.3 1.5" in info and "FORMAT=32-bit_rle_rgbe" in info
    assert "PRIMARIES=" in info and "CAPDATE=" in info and "GMT=" in info
    # the resolution normaspect gives, the same as real rpict's
    theirs = run(["rpict", "-x", "48", "-y", "48", "-vf", "room.vf", "room.oct"], cwd=EXAMPLES)
    assert read_picture(theirs).pixels.shape == read_picture(picture).pixels.shape
    # pvalue gives back our pixels; pfilt and pcomb process the picture; ra_tiff converts it
    vals = np.frombuffer(run(["pvalue", "-h", "-H", "-df", str(picture)]), np.float32)
    np.testing.assert_allclose(vals.reshape(read_picture(picture).pixels.shape), read_picture(picture).pixels,
                               rtol=1e-6)
    assert read_picture(run(["pfilt", "-1", "-x", "/2", "-y", "/2", str(picture)])).pixels.shape[1] == 24
    assert read_picture(run(["pcomb", "-s", ".5", str(picture)])).pixels.shape[1] == 48
    run(["ra_tiff", str(picture), str(tmp_path / "room.tif")])
    assert (tmp_path / "room.tif").stat().st_size > 0
    # the VIEW= line gives the view back to Radiance: vwrays reads it from the picture
    assert run(["vwrays", "-d", str(picture)]).split()[:4] == [b"-x", b"48", b"-y", b"36"]


def test_stderr_as_quiet_as_rpicts():
    """A plain render writes nothing to stderr, as real rpict's: on a machine without a GPU, Warp's native
    "Could not find or load the NVIDIA CUDA driver" line is not passed on (the CPU device is what renders)."""
    args = ["-x", "8", "-y", "8", "-vf", "room.vf", "room.oct"]
    theirs = subprocess.run(["rpict", *args], cwd=EXAMPLES, capture_output=True)
    ours = rpict_gpu(args)
    assert theirs.returncode == 0 and ours.returncode == 0
    assert theirs.stderr == b"" and ours.stderr == b"", ours.stderr.decode()


def test_output_primaries(picture):
    """-pc: rpict's scolor_out keeps a 3-sample RGB as it is for other primaries, so only the header's PRIMARIES=
    changes (as real rpict's); -pc of the standard primaries is -pRGB; unreasonable ones: rpict's error."""
    prims = [".68", ".32", ".265", ".69", ".15", ".06", ".3127", ".329"]
    p = rpict_gpu(["-x", "48", "-y", "48", "-vf", "room.vf", "-pc", *prims, "room.oct"])
    assert p.returncode == 0 and b"-pc" not in p.stderr
    theirs = run(["rpict", "-x", "8", "-y", "8", "-vf", "room.vf", "-pc", *prims, "room.oct"], cwd=EXAMPLES)
    line = [h for h in read_picture(theirs).header if h.startswith("PRIMARIES=")]
    assert line and line == [h for h in read_picture(p.stdout).header if h.startswith("PRIMARIES=")]
    np.testing.assert_array_equal(read_picture(p.stdout).pixels, read_picture(picture).pixels)
    p = rpict_gpu(["-x", "8", "-y", "8", "-vf", "room.vf", "-pc", "1", "1", "1", "1", ".15", ".06", ".3", ".3",
                   "room.oct"])
    assert p.returncode == 1 and b"illegal primary chromaticities" in p.stderr


def test_evalglare_reads_a_fisheye(tmp_path):
    p = rpict_gpu(["-x", "64", "-y", "64", "-vta", "-vp", "2", "1", "1.2", "-vd", "0", "1", "0",
                   "-vh", "180", "-vv", "180", "room.oct"])
    assert p.returncode == 0, p.stderr.decode()
    pic = tmp_path / "fish.hdr"
    pic.write_bytes(p.stdout)
    out = run(["evalglare", "-d", str(pic)]).decode()
    assert "dgp" in out.lower() or "DGP" in out


def test_xyz_output(tmp_path):
    ours = rpict_gpu(["-x", "32", "-y", "32", "-vf", "room.vf", "-pXYZ", "room.oct"]).stdout
    theirs = run(["rpict", "-x", "32", "-y", "32", "-vf", "room.vf", "-pXYZ", "-ps", "1", "-pj", "0",
                  "-dt", "0", "room.oct"], cwd=EXAMPLES)
    a, b = read_picture(ours), read_picture(theirs)
    assert a.format == b.format == "32-bit_rle_xyze"
    assert "PRIMARIES" not in "".join(a.header)
    # X, Y (luminance, cd/m2) and Z of the whole picture as real rpict computes them
    np.testing.assert_allclose(a.pixels.reshape(-1, 3).mean(0), b.pixels.reshape(-1, 3).mean(0), rtol=0.03)


def test_oiio_outputs(picture, tmp_path):
    import OpenImageIO as oiio
    hdr = read_picture(picture).pixels
    for ext in (".exr", ".tif", ".png"):
        out = tmp_path / f"room{ext}"
        p = rpict_gpu(["-x", "48", "-y", "48", "-vf", "room.vf", "-o", str(out), "room.oct"])
        assert p.returncode == 0 and p.stdout == b"", p.stderr.decode()
        img = oiio.ImageInput.open(str(out))
        data = img.read_image()
        desc = img.spec().getattribute("ImageDescription")
        img.close()
        assert data.shape == hdr.shape and "VIEW=" in desc
        if ext != ".png":   # float radiance, equal to the RGBE picture's to its precision
            # (RGBE keeps 8 bits relative to each pixel's largest channel)
            assert np.all(np.abs(data - hdr) <= 0.01 * hdr.max(axis=-1, keepdims=True) + 1e-6)


def test_never_clobbers(tmp_path):
    for name in ("old.hdr", "old.exr"):
        out = tmp_path / name
        out.write_bytes(b"precious")
        p = rpict_gpu(["-x", "16", "-y", "16", "-vf", "room.vf", "-o", str(out), "room.oct"])
        assert p.returncode == 2 and out.read_bytes() == b"precious"              # rpict's system error
        assert p.stderr.decode().count("\n") == 1 and "system - " in p.stderr.decode()


def test_internal_error_is_one_line(tmp_path, monkeypatch, capsys):
    """A failure inside the renderer (here render() raising, as the Overflow of a glass-split queue once did)
    is reported as Radiance's error(INTERNAL) is: one line, exit 3, no traceback, no output file."""
    import rpict_gpu.cli as cli
    import rpict_gpu.render as render

    def broken(*args, **kwargs):
        raise RuntimeError("queue of 12 entries\noverflowed")

    monkeypatch.setattr(render, "render", broken)
    monkeypatch.chdir(EXAMPLES)
    monkeypatch.delenv("RPICT_GPU_TRACEBACK", raising=False)
    out = tmp_path / "out.hdr"
    monkeypatch.setattr(sys, "argv", ["rpict-gpu", "-x", "8", "-y", "8", "-vf", "room.vf", "-o", str(out), "room.oct"])
    with pytest.raises(SystemExit) as stop:
        cli.main()
    err = capsys.readouterr()
    assert stop.value.code == 3 and not out.exists() and err.out == ""
    assert err.err.endswith("rpict-gpu: internal - RuntimeError: queue of 12 entries overflowed "
                            "(RPICT_GPU_TRACEBACK=1 shows where)\n")
    assert "Traceback" not in err.err and err.err.count("\n") == 1
    monkeypatch.setenv("RPICT_GPU_TRACEBACK", "1")       # for whoever debugs it: the exception itself
    with pytest.raises(RuntimeError):
        cli.main()


BAD = [                                         # (arguments, message, rpict's class: test_exit_status.py)
    (["nosuch.oct"], "nosuch.oct", "system"),
    (["-vf", "nosuch.vf", "room.oct"], 'cannot open view file "nosuch.vf"', "system"),
    (["-qq", "room.oct"], "command line error at '-qq'", "fatal"),
    (["-x", "abc", "room.oct"], "command line error at '-x'", "fatal"),
    (["-vth", "-vh", "200", "room.oct"], "illegal", "fatal"),
    (["room.rad"], "room.rad", "fatal"),
]


def test_illegal_light_source(tmp_path):
    """A cone cannot be a light source: rpict stops with "illegal material"."""
    (tmp_path / "s.rad").write_text("void light l 0 0 3 1 1 1\nl cone c 0 0 8 0 0 0 0 0 1 .5 .1\n")
    (tmp_path / "s.oct").write_bytes(run(["oconv", "s.rad"], cwd=tmp_path))
    theirs = subprocess.run(["rpict", "-x", "8", "-y", "8", "s.oct"], cwd=tmp_path, capture_output=True)
    ours = rpict_gpu(["-x", "8", "-y", "8", "s.oct"], cwd=tmp_path)
    assert theirs.returncode != 0 and b"illegal material" in theirs.stderr
    assert ours.returncode == 1 and b'cone "c": illegal material' in ours.stderr and ours.stdout == b""


@pytest.mark.parametrize("args,message,kind", BAD)
def test_bad_input_one_line(args, message, kind):
    p = rpict_gpu(args)
    err = p.stderr.decode()
    assert p.returncode == (2 if kind == "system" else 1) and p.stdout == b""
    assert err.startswith(f"rpict-gpu: {kind} - ") and message in err and err.count("\n") == 1, err
    assert "Traceback" not in err


def test_octree_from_stdin(picture):
    data = (EXAMPLES / "room.oct").read_bytes()
    p = rpict_gpu(["-x", "48", "-y", "48", "-vf", "room.vf"], input=data)
    assert p.returncode == 0, p.stderr.decode()
    np.testing.assert_array_equal(read_picture(p.stdout).pixels, read_picture(picture).pixels)


def test_unhonoured_options_warn_once():
    p = rpict_gpu(["-x", "16", "-y", "16", "-vf", "room.vf", "-cs", "5", "-ps", "4", "-ab", "2", "-ss", "4",
                   "-cs", "4", "-dr", "2", "-dp", "256", "-pm", ".5", "room.oct"])
    err = p.stderr.decode()
    assert p.returncode == 0
    assert err.count("-cs") == 1 and "every pixel is computed" in err and "-ab" not in err
    assert "-pm" not in err                     # honoured (it blurs only within -S sequences, as rpict's)
    assert err.count("-ss 4: one sample per rough specular") == 1     # one specular sample, weighted
    # -dr is honoured (virtual sources), and -dp changes nothing without them: neither warns here
    assert "-dr" not in err and "-dp" not in err
    quiet = rpict_gpu(["-w-", "-x", "16", "-y", "16", "-vf", "room.vf", "-cs", "4", "room.oct"])
    assert b"-cs" not in quiet.stderr
    # RGB: what we render; -ps 1: every pixel, as here (then -pt does nothing in rpict either)
    rgb = rpict_gpu(["-x", "16", "-y", "16", "-vf", "room.vf", "-cs", "3", "-ps", "1", "-pt", ".1", "room.oct"])
    assert rgb.returncode == 0 and b"-cs" not in rgb.stderr and b"every pixel" not in rgb.stderr


def test_defaults_and_version():
    ours = rpict_gpu(["-defaults"]).stdout.decode()
    theirs = run(["rpict", "-defaults"]).decode()
    assert ours.startswith(theirs)
    assert "rpict-gpu" in rpict_gpu(["-version"]).stdout.decode()


def test_progress_report():
    p = rpict_gpu(["-t", "1", "-x", "16", "-y", "16", "-vf", "room.vf", "room.oct"])
    err = p.stderr.decode()
    assert "100.00% after" in err and "rays/s" in err


def test_pattern_on_a_material_warns(tmp_path):
    """A modifier we do not yet compile (a mixture inside a mixture) on a material is named, never silently
    dropped."""
    (tmp_path / "s.rad").write_text("void brightfunc half 2 .5 . 0 0\nvoid mixfunc inner 4 half void .5 . 0 0\n"
                                    "void mixfunc bf 4 inner void .5 . 0 0\nbf plastic p 0 0 5 .5 .5 .5 0 0\n"
                                    "void light l 0 0 3 10 10 10\nl sphere s 0 0 4 0 0 3 .5\n"
                                    "p sphere b 0 0 4 0 0 0 1\n")
    (tmp_path / "s.oct").write_bytes(run(["oconv", "s.rad"], cwd=tmp_path))
    p = rpict_gpu(["-x", "8", "-y", "8", "-vp", "0", "-5", "0", "-vd", "0", "1", "0", "s.oct"], cwd=tmp_path)
    assert p.returncode == 0 and b"a mixture inside a mixture is not yet supported" in p.stderr


VIEWS = b"rvu -vp 2 1.5 1.2 -vd 1 0 0\nnot a view\nVIEW= -vd 0 1 0\nrpict -vh 40 -vv 30\n"


def test_sequence_of_views_from_stdin(tmp_path):
    """-S: rpict's sequence, one frame per view line of the standard input (each changing the view before:
    rpict's nextview), files named by -o's %d from -S's number, FRAME= in each header, an existing frame
    left as it is; at -ab 0 each frame is real rpict's, pixel for pixel (radcompare's tolerances)."""
    import radcompare
    oct_path = EXAMPLES / "room.oct"
    base = ["-x", "24", "-y", "24", "-ps", "1", "-pj", "0", "-dj", "0", "-ab", "0"]
    (tmp_path / "fr004.hdr").write_bytes(b"mine")
    p = rpict_gpu(["-S", "3", "-o", str(tmp_path / "fr%03d.hdr"), *base, str(oct_path)], input=VIEWS)
    assert p.returncode == 0, p.stderr.decode()[-1500:]
    assert (tmp_path / "fr004.hdr").read_bytes() == b"mine"              # not clobbered, as rpict
    run(["rpict", "-S", "3", "-o", str(tmp_path / "rp%03d.hdr"), *base, "-dt", "0", str(oct_path)], input=VIEWS)
    for n in (3, 5):
        ours, theirs = tmp_path / f"fr00{n}.hdr", tmp_path / f"rp00{n}.hdr"
        head = [ln for ln in run(["getinfo", str(ours)]).decode().splitlines() if "FRAME" in ln or "VIEW" in ln]
        want = [ln for ln in run(["getinfo", str(theirs)]).decode().splitlines() if "FRAME" in ln or "VIEW" in ln]
        assert head == [ln.replace(str(theirs), str(ours)) for ln in want] and f"FRAME={n}" in head[0]
        radcompare.assert_matches(read_picture(ours).pixels, read_picture(theirs).pixels)
    # to the standard output: the frames one after another; no view on the input: a warning
    p = rpict_gpu(["-S", "1", *base, str(oct_path)], input=VIEWS)
    assert p.returncode == 0 and p.stdout.count(b"#?RADIANCE") == 3
    p = rpict_gpu(["-S", "1", *base, str(oct_path)], input=b"")
    assert p.returncode == 0 and p.stdout == b"" and b"warning - no output produced" in p.stderr
    p = rpict_gpu(["-S", "1", *base, str(oct_path)], input=b"VIEW= -vh 200\n")      # setview refuses it
    assert p.returncode == 1 and p.stdout == b"" and b"Traceback" not in p.stderr
    assert p.stderr.decode().strip().splitlines()[-1] == "rpict-gpu: fatal - illegal horizontal view size"


def test_motion_blur_in_a_sequence(tmp_path):
    """-pm: within -S, each pixel's ray moved a random share (up to -pm / 2 either way) toward the previous
    frame's ray for the same pixel (rpict's lastview: none for the first frame at -S 1, the command line's
    view for it at -S 2); none without -S.  Against real rpict, frames 45 degrees of turn apart: each frame's
    mean within 3% (measured: under 1.7%), and its 8 x 8 pixel blocks within 7% RMS (measured: 3.5% to 4.7%; rpict
    draws each pixel's share from its quasi-random urand, we from a random number: the same blur, other noise),
    where rpict's frames without -pm are 11% to 19% from them; the first frame at -S 1 as rpict's, per pixel."""
    import radcompare
    oct_path = EXAMPLES / "room.oct"
    views = b"VIEW= -vp 2 1.5 1.2 -vd 1 0 0\nVIEW= -vd 1 1 0\nVIEW= -vd 0 1 0\n"
    base = ["-x", "48", "-y", "48", "-ps", "1", "-pj", "0", "-dj", "0", "-ab", "0", "-vh", "40", "-vv", "40",
            "-vp", "2", "1.5", "1.2", "-vd", "0", "1", "0"]

    def blocks(px):
        y = px.mean(-1)
        return y.reshape(6, 8, 6, 8).mean(axis=(1, 3))

    def rms(a, b):
        return float(np.sqrt(((blocks(a) - blocks(b)) ** 2).mean()) / blocks(b).mean())

    for start in ("1", "2"):
        p = rpict_gpu(["-S", start, "-o", str(tmp_path / f"f{start}_%d.hdr"), "-pm", "1", *base, str(oct_path)],
                      input=views)
        assert p.returncode == 0, p.stderr.decode()[-1500:]
        for name, pm in (("r", ["-pm", "1"]), ("n", [])):
            run(["rpict", "-S", start, "-o", str(tmp_path / f"{name}{start}_%d.hdr"), *pm, *base, "-dt", "0",
                 str(oct_path)], input=views)
        for n in range(int(start), int(start) + 3):
            ours, theirs, sharp = (read_picture(tmp_path / f"{k}{start}_{n}.hdr").pixels for k in "frn")
            if n == 1:
                radcompare.assert_matches(ours, theirs)             # the first frame at -S 1: not blurred
                continue
            radcompare.assert_matches(ours, theirs, mean_tol=0.03, per_pixel=False)
            assert rms(ours, theirs) < 0.07 and rms(sharp, theirs) > 0.1, (start, n)
    k = ["-x", "48", "-y", "48", "-vf", "room.vf"]      # without -S: no blur
    for name, args in (("single.hdr", ["-pm", "1", *k]), ("single0.hdr", k)):
        assert rpict_gpu(["-o", str(tmp_path / name), *args, str(oct_path)]).returncode == 0
    np.testing.assert_array_equal(read_picture(tmp_path / "single.hdr").pixels,
                                  read_picture(tmp_path / "single0.hdr").pixels)


def test_recover_a_killed_picture(tmp_path):
    """-r and -ro (rpict's salvage): the complete scanlines of a picture a killed run left are kept, the rest
    rendered (as a whole render makes them), the recovered file removed (-ro: the output takes its name); its
    header's view and size are used; a recover file of another size with no view: fatal, the file kept; in a
    sequence, -r N restarts at frame N from its own file."""
    oct_path = EXAMPLES / "room.oct"
    base = ["-x", "64", "-y", "64", "-ps", "1", "-pj", "0", "-dj", "0", "-ab", "0", "-vf", "room.vf"]
    full = run(["rpict", *base, str(oct_path)], cwd=EXAMPLES)
    part = full[:len(full) * 2 // 5]                 # killed about a third of the way
    kept = read_picture_rows(part)
    assert 5 < len(kept) < 40
    ours = tmp_path / "ours.hdr"
    assert rpict_gpu([*base, "-o", str(ours), str(oct_path)]).returncode == 0
    whole = read_picture(ours).pixels
    (tmp_path / "a.hdr").write_bytes(part)
    p = rpict_gpu([*base, "-ro", str(tmp_path / "a.hdr"), str(oct_path)])
    assert p.returncode == 0, p.stderr.decode()
    got = read_picture(tmp_path / "a.hdr").pixels
    np.testing.assert_array_equal(got[:len(kept)], kept)
    np.testing.assert_array_equal(got[len(kept):], whole[len(kept):])
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.hdr", "ours.hdr"]      # no rf file left
    (tmp_path / "b.hdr").write_bytes(part)
    p = rpict_gpu([*base, "-r", str(tmp_path / "b.hdr"), str(oct_path)])
    assert p.returncode == 0 and not (tmp_path / "b.hdr").exists()
    np.testing.assert_array_equal(read_picture(p.stdout).pixels, got)
    # the view and size from the file's header
    other = run(["rpict", "-x", "40", "-y", "40", "-ps", "1", "-pj", "0", "-ab", "0", "-vf", "room.vf", "-vh", "40",
                 "-vv", "30", str(oct_path)], cwd=EXAMPLES)
    (tmp_path / "c.hdr").write_bytes(other[:len(other) // 2])
    assert rpict_gpu([*base, "-ro", str(tmp_path / "c.hdr"), str(oct_path)]).returncode == 0
    c = read_picture(tmp_path / "c.hdr")
    assert c.view == read_picture(other).view and "-vh 40 -vv 30" in c.view
    assert c.pixels.shape == read_picture(other).pixels.shape
    # no view in the header (neither VIEW= nor rpict's command line, which isview also takes) and another size:
    # fatal, the file as it was
    bad = re.sub(rb"(VIEW=|rpict )[^\n]*\n", b"", other[:len(other) // 2])
    (tmp_path / "d.hdr").write_bytes(bad)
    p = rpict_gpu([*base, "-ro", str(tmp_path / "d.hdr"), str(oct_path)])
    err = p.stderr.decode()
    assert p.returncode == 1 and "cannot recover view parameters" in err and "resolution mismatch" in err
    assert (tmp_path / "d.hdr").read_bytes() == bad and not list(tmp_path.glob("rf*"))
    # -S with -r N: the views before frame N skipped, frame N recovered from its own file, later frames as usual
    seqdir = tmp_path / "seq"
    seqdir.mkdir()
    views = b"VIEW= -vd 1 0 0\nVIEW= -vd 1 1 0\nVIEW= -vd 0 1 0\n"
    frames = [*base, "-S", "1", "-o", str(seqdir / "f%d.hdr"), str(oct_path)]
    assert rpict_gpu(frames, input=views).returncode == 0
    second = read_picture(seqdir / "f2.hdr").pixels
    data = (seqdir / "f2.hdr").read_bytes()
    (seqdir / "f2.hdr").write_bytes(data[:len(data) // 2])
    (seqdir / "f3.hdr").unlink()
    kept = read_picture_rows(data[:len(data) // 2])
    p = rpict_gpu([*frames[:-1], "-r", "2", str(oct_path)], input=views)
    assert p.returncode == 0, p.stderr.decode()
    again = read_picture(seqdir / "f2.hdr").pixels
    np.testing.assert_array_equal(again[:len(kept)], kept)
    np.testing.assert_array_equal(again[len(kept):], second[len(kept):])
    assert sorted(x.name for x in seqdir.iterdir()) == ["f1.hdr", "f2.hdr", "f3.hdr"]
    p = rpict_gpu([*frames[:-1], "-r", "5", str(oct_path)], input=views)
    assert p.returncode == 1 and "unexpected EOF on view input" in p.stderr.decode()


def read_picture_rows(data: bytes):
    """The complete scanlines of a truncated picture (through rpict-gpu's salvage)."""
    import tempfile

    from rpict_gpu.picture import picture_size, salvage_scanlines
    with tempfile.NamedTemporaryFile(suffix=".hdr", delete=False) as f:
        f.write(data)
    try:
        w, h = picture_size(f.name)
        return salvage_scanlines(f.name, w, h)
    finally:
        Path(f.name).unlink()


def test_sequence_shares_one_cache(tmp_path):
    """-S with the irradiance cache: later frames start from the records of the frames before (rpict keeps
    its records in memory across frames) and build only what they add; each frame's mean within the cache's
    5% of real rpict's frame."""
    import radcompare
    oct_path = EXAMPLES / "room.oct"
    base = ["-x", "24", "-y", "24", "-ab", "1", "-aa", ".1", "-ad", "256", "-as", "64"]
    p = rpict_gpu(["-S", "1", "-t", "100", "-o", str(tmp_path / "fr%d.hdr"), *base, str(oct_path)], input=VIEWS)
    assert p.returncode == 0, p.stderr.decode()[-1500:]
    err = p.stderr.decode()
    assert err.count("FRAME ") == 3
    m = re.findall(r"(\d+) records from the frames before", err)
    assert len(m) == 2 and 0 < int(m[0]) < int(m[1]), err[-2000:]
    run(["rpict", "-S", "1", "-o", str(tmp_path / "rp%d.hdr"), *base, str(oct_path)], input=VIEWS)
    for n in (1, 2, 3):
        radcompare.assert_matches(read_picture(tmp_path / f"fr{n}.hdr").pixels,
                                  read_picture(tmp_path / f"rp{n}.hdr").pixels, mean_tol=0.05, per_pixel=False)


def test_a_signal_leaves_the_finished_scanlines_which_both_programs_recover(tmp_path, monkeypatch, capsys):
    """A signal mid-picture (here raised as the third band of rows finishes): the scanlines finished by then
    are in the -o file, as a killed rpict leaves them; real rpict's -ro and ours complete it, each to real
    rpict's whole picture."""
    from rpict_gpu import cli
    base = ["-x", "64", "-y", "64", "-ps", "1", "-pj", "0", "-dj", "0", "-ab", "0", "-st", "1", "-vf", "room.vf"]
    whole = read_picture(run(["rpict", *base, "-dt", "0", "room.oct"], cwd=EXAMPLES)).pixels
    bands = []

    def interrupted(self, done, total, rays=0):
        bands.append(done)
        if len(bands) == 3:
            raise cli.Interrupted("Terminate")
    monkeypatch.setattr(cli._Report, "__call__", interrupted)
    monkeypatch.chdir(EXAMPLES)
    killed = tmp_path / "killed.hdr"
    with pytest.raises(cli.Interrupted):
        cli.run([*base, "-t", "1000", "-o", str(killed), "room.oct"])
    kept = read_picture_rows(killed.read_bytes())
    assert len(kept) == bands[-1] and 0 < len(kept) < len(whole)
    radcompare.assert_matches(kept, whole[:len(kept)], edge_shift=True)
    monkeypatch.undo()
    for who in ("rpict", "rpict-gpu"):
        part = tmp_path / f"{who}.hdr"
        part.write_bytes(killed.read_bytes())
        if who == "rpict":
            run(["rpict", *base, "-dt", "0", "-ro", str(part), "room.oct"], cwd=EXAMPLES)
        else:
            assert rpict_gpu([*base, "-ro", str(part), "room.oct"]).returncode == 0
        done = read_picture(part).pixels
        np.testing.assert_array_equal(done[:len(kept)], kept)            # the finished rows kept as they were
        radcompare.assert_matches(done, whole, edge_shift=True)          # (float32's edges: a pixel's shift)


def test_a_signal_exits_as_rpict(monkeypatch, capsys):
    """rpict's sigdie: "signal - <name>" and exit status 3, for SIGTERM and SIGHUP (caught) and SIGINT."""
    from rpict_gpu import cli
    for raised, name in ((cli.Interrupted("Terminate"), "Terminate"), (cli.Interrupted("Hangup"), "Hangup"),
                         (KeyboardInterrupt(), "Interrupt")):
        def stopped(argv, e=raised):
            raise e
        monkeypatch.setattr(cli, "run", stopped)
        with pytest.raises(SystemExit) as ex:
            cli.main()
        assert ex.value.code == 3
        assert capsys.readouterr().err == f"rpict-gpu: signal - {name}\n"

"""Radiance pictures: our bytes equal real Radiance's, and real Radiance
tools read what we write (pvalue, getinfo, pfilt, pcomb)."""

from __future__ import annotations

import io

import numpy as np
import pytest

from radiance_tools import run
from rpict_gpu.picture import encode_scanline, float_to_rgbe, read_picture, rgbe_to_float, write_picture


def _body(pic: bytes) -> bytes:
    """The bytes after the header and the resolution line."""
    rest = pic[pic.index(b"\n\n") + 2:]
    return rest[rest.index(b"\n") + 1:]


def _pvalue_picture(img: np.ndarray) -> bytes:
    h, w, _ = img.shape
    txt = "\n".join("%.9g %.9g %.9g" % tuple(p) for p in img.reshape(-1, 3).astype(np.float64))
    return run(["pvalue", "-r", "-h", "-d", "-y", str(h), "+x", str(w)], input=txt.encode())


def _ours(img: np.ndarray) -> bytes:
    f = io.BytesIO()
    write_picture(f, img, ["#?RADIANCE"])
    return f.getvalue()


def _test_image(h, w, seed=1):
    rng = np.random.default_rng(seed)
    img = rng.lognormal(0, 3, (h, w, 3)).astype(np.float32)
    if w > 40:
        img[0, 5:40] = img[0, 5]            # a long run
        img[h // 2, :] = 0.0                # a black scanline
        img[-1, 10:13] = img[-1, 10]        # a short run of 3
        img[-1, 20:22] = img[-1, 20]        # and of 2
        img[-1, 30:160] = 2.0 if w > 160 else 1.0  # a run longer than 127
    img[..., 1] *= 1e-3                     # channels far below the maximum
    return img


@pytest.mark.parametrize("h,w", [(6, 300), (4, 17), (3, 16), (2, 9), (5, 64)])
def test_bytes_equal_radiance(h, w):
    img = _test_image(h, w)
    theirs = _pvalue_picture(img)
    assert _body(_ours(img)) == _body(theirs)


def test_extreme_values_encode_as_setcolr():
    vals = np.array([[0, 0, 0], [1e-33, 0, 0], [1, 1, 1], [1e30, 5e29, 1], [-1, 2, 3],
                     [0.5, 0.25, 0.125], [3.999, 4.0, 4.001]], dtype=np.float32)
    img = np.repeat(vals[None], 3, axis=0)
    assert _body(_ours(img)) == _body(_pvalue_picture(img))
    # decoding matches pvalue's reading of the same bytes
    pv = np.frombuffer(run(["pvalue", "-h", "-H", "-df"], input=_ours(img)), np.float32)
    np.testing.assert_allclose(pv.reshape(-1, 3),
                               rgbe_to_float(float_to_rgbe(img)).reshape(-1, 3), rtol=1e-6)


def test_radiance_tools_read_ours(tmp_path):
    img = _test_image(20, 50)
    p = tmp_path / "ours.hdr"
    p.write_bytes(_ours(img))
    info = run(["getinfo", str(p)]).decode()
    assert "FORMAT=32-bit_rle_rgbe" in info
    assert run(["getinfo", "-d", str(p)]).decode().split(":")[1].split() == ["-Y", "20", "+X", "50"]
    # pfilt halves it; our reader reads pfilt's output
    half = read_picture(run(["pfilt", "-1", "-x", "/2", "-y", "/2", str(p)]))
    assert half.pixels.shape == (10, 25, 3)
    # pcomb doubles it
    doubled = read_picture(run(["pcomb", "-s", "2", str(p)])).pixels
    np.testing.assert_allclose(doubled, 2 * rgbe_to_float(float_to_rgbe(img)), rtol=0.02, atol=1e-30)


@pytest.mark.parametrize("orient", ["-Y {h} +X {w}", "+Y {h} +X {w}", "-Y {h} -X {w}",
                                    "+X {w} -Y {h}", "-X {w} +Y {h}"])
def test_reader_orientations(orient):
    """pflip/protate write other orientations; all read back as the same image."""
    img = _test_image(5, 20)
    h, w = 5, 20
    pic = _ours(img)
    txt = np.frombuffer(run(["pvalue", "-h", "-H", "-df", "-o"], input=pic), np.float32)
    rows = txt.astype(float).reshape(h, w, 3)
    # pvalue -r takes any orientation on its command line
    args = orient.format(h=h, w=w).split()
    vals = rows
    order = {"-Y": lambda a: a, "+Y": lambda a: a[::-1]}
    # write values in the order the orientation names, then let pvalue -r build the picture
    if args[0] in ("-Y", "+Y"):
        v = order[args[0]](vals)
        if args[2] == "-X":
            v = v[:, ::-1]
    else:   # column-major
        v = np.transpose(vals, (1, 0, 2))
        if args[0] == "-X":
            v = v[::-1]
        if args[2] == "+Y":
            v = v[:, ::-1]
    text = "\n".join("%.9g %.9g %.9g" % tuple(p) for p in v.reshape(-1, 3))
    other = run(["pvalue", "-r", "-h", "-d", *args], input=text.encode())
    back = read_picture(other).pixels
    np.testing.assert_allclose(back, rows.astype(np.float32), rtol=1e-5)


def test_old_style_runs_and_exposure():
    """Old-style (1,1,1,n) repeat runs and EXPOSURE, written by hand as old
    Radiance did, read as the real pvalue reads them."""
    px = bytes([100, 50, 25, 130])
    line = px + bytes([1, 1, 1, 19])              # 20 equal pixels
    pic = b"#?RADIANCE\nEXPOSURE=2\nEXPOSURE=1.5\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 20\n" + line + line
    ours = read_picture(pic)
    assert ours.exposure == 3.0
    theirs = np.frombuffer(run(["pvalue", "-h", "-H", "-df", "-o"], input=pic), np.float32).reshape(2, 20, 3)
    # pvalue -o undoes the exposure
    np.testing.assert_allclose(ours.pixels / ours.exposure, theirs, rtol=1e-5)


def test_flat_scanlines_for_narrow_pictures():
    colr = float_to_rgbe(_test_image(1, 10)[0])
    assert encode_scanline(colr) == colr.tobytes()

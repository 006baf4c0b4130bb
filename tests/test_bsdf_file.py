"""XML BSDF files read as Radiance's libBSDF reads them (radparse/bsdf.py), against real checkBSDF's report of the
same file: each component's Lambertian part, its largest directional-hemispherical scattering and its smallest
patch (as an angle), and whether it is in colour.  Files: radiance-test's sawtooth.xml (genBSDF: front
reflection only), files real wrapBSDF makes from matrices written here (Klems Full and Half; a Rows file made
from a Columns one; CIE-X and CIE-Z blocks: colour), tensor trees real bsdf2ttree and wrapBSDF make
(bsdf_trees.py: isotropic and anisotropic, grey and in colour), and broken files."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from bsdf_trees import make_trees
from radiance_tools import SCENES, run
from radparse.bsdf import KLEMS, read_bsdf
from radparse.bsdf_tree import avg_box, box_averages, leaves, lookup
from radparse.errors import RadError

# checkBSDF's rows, in its order, and the component each reports (src/cv/checkBSDF.c)
REPORT = (("Interior Refl", "rf", "r_lamb_front"), ("Exterior Refl", "rb", "r_lamb_back"),
          ("Int->Ext Trans", "tf", "t_lamb_front"), ("Ext->Int Trans", "tb", "t_lamb_back"))


def _checkbsdf(path) -> tuple[dict, bool]:
    out = run(["checkBSDF", str(path)]).decode()
    rows = {}
    for name, _, _ in REPORT:
        m = re.search(re.escape(name) + r"\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)%\s+([\d.]+) deg", out)
        assert m, out
        rows[name] = [float(x) for x in m.groups()]
    return rows, "Color: 1" in out


def _matrices(tmp_path, basis: str, seed: int) -> dict:
    """Matrix files for wrapBSDF (rows: outgoing patches): a transmission with a peak along the view and a
    floor, two reflections with floors of their own."""
    b = KLEMS[basis]
    n, ohm = b.nangles, b.ohm()
    rng = np.random.default_rng(seed)
    mats = {"tf": 0.06 + 0.15 * np.eye(n) / ohm[None, :] + rng.uniform(0, 0.02, (n, n)),
            "rf": 0.1 + rng.uniform(0, 0.2, (n, n)), "rb": 0.004 + rng.uniform(0, 0.05, (n, n))}
    for k, m in mats.items():
        np.savetxt(tmp_path / f"{k}.txt", m, fmt="%.6g")
    return mats


def _wrap(tmp_path, name: str, args: list[str]) -> str:
    path = tmp_path / name
    path.write_bytes(run(["wrapBSDF", *args], cwd=tmp_path))
    return str(path)


def _assert_as_checkbsdf(path) -> None:
    """Our reading of ``path`` reports what checkBSDF reports, to its printed precision."""
    rows, color = _checkbsdf(path)
    sd = read_bsdf(path)
    assert sd.color == color
    for name, side, lamb in REPORT:
        m, lam = getattr(sd, side), getattr(sd, lamb)
        want = rows[name]
        # in colour, libBSDF dithers each value's chromaticity to 8 bits of u' and v' before it takes the minima of
        # the sharpened primaries: the Lambertian part's X, Y and Z within 2% then (measured: its Y 1% lower)
        x, y = sd.lamb_xy.get(lamb, (1 / 3, 1 / 3))
        tol = dict(rel=0.02) if lamb in sd.lamb_xy else dict(abs=0.051)
        assert 100.0 * lam == pytest.approx(want[1], **tol), name
        if lam > 0.0:
            assert 100.0 * lam * x / y == pytest.approx(want[0], **tol), name
            assert 100.0 * lam * (1 - x - y) / y == pytest.approx(want[2], **tol), name
        if m is None:
            assert want[3] == pytest.approx(lam, abs=0.051) and want[4] == 180.0, name    # (checkBSDF: Lamb, not %)
        else:
            assert 100.0 * (lam + m.max_hemi) == pytest.approx(want[3], abs=0.051), name
            assert math.sqrt(m.min_proj_sa / math.pi) * 360.0 / math.pi == pytest.approx(want[4], abs=0.0051), name


def test_sawtooth_as_checkbsdf():
    _assert_as_checkbsdf(SCENES / "radiance-test" / "sawtooth.xml")
    sd = read_bsdf(SCENES / "radiance-test" / "sawtooth.xml")
    assert sd.rf is not None and sd.rb is None and sd.tf is None and sd.tb is None


@pytest.mark.parametrize("basis,flag", [("lbnl/klems full", "kf"), ("lbnl/klems half", "kh")])
def test_wrapped_matrices_as_checkbsdf(tmp_path, basis, flag):
    _matrices(tmp_path, basis, 1)
    path = _wrap(tmp_path, "w.xml", ["-a", flag, "-tf", "tf.txt", "-rf", "rf.txt", "-rb", "rb.txt"])
    _assert_as_checkbsdf(path)
    sd = read_bsdf(path)
    assert sd.tf is None and sd.tb is not None        # WINDOW 6's "Transmission Front" is Radiance's back
    assert sd.t_lamb_front == sd.t_lamb_back > 0.0


def test_rows_and_columns_read_alike(tmp_path):
    """IncidentDataStructure Rows: the same matrices, each block written transposed (checked by checkBSDF)."""
    _matrices(tmp_path, "lbnl/klems full", 2)
    cols = _wrap(tmp_path, "cols.xml", ["-a", "kf", "-tf", "tf.txt", "-rf", "rf.txt"])
    text = open(cols).read()
    assert "<IncidentDataStructure>Columns</IncidentDataStructure>" in text
    n = KLEMS["lbnl/klems full"].nangles

    def transpose(m):
        vals = np.asarray(re.findall(r"[-+.\deE]+", m.group(2)), float).reshape(n, n).T
        return m.group(1) + "\n" + "\n".join(" ".join(f"{v:.6g}" for v in row) for row in vals) + "\n" + m.group(3)
    rows_text = re.sub(r"(<ScatteringData>)(.*?)(</ScatteringData>)", transpose, text, flags=re.S)
    rows_text = rows_text.replace("<IncidentDataStructure>Columns", "<IncidentDataStructure>Rows")
    rows = tmp_path / "rows.xml"
    rows.write_text(rows_text)
    _assert_as_checkbsdf(rows)
    a, b = read_bsdf(cols), read_bsdf(rows)
    for side in ("rb", "tb"):               # (wrapBSDF -rf is WINDOW 6's front: Radiance's back)
        np.testing.assert_allclose(getattr(a, side).raw, getattr(b, side).raw, rtol=1e-6, atol=1e-9)


def test_colour_as_checkbsdf(tmp_path):
    """CIE-X and CIE-Z blocks: the Lambertian parts taken out per sharpened primary (subtract_min), their XYZ as
    checkBSDF reports them."""
    mats = _matrices(tmp_path, "lbnl/klems full", 3)
    rng = np.random.default_rng(5)                       # a bluish transmission with a floor: a coloured diffuse part
    np.savetxt(tmp_path / "x.txt", mats["tf"] * rng.uniform(0.85, 0.95, mats["tf"].shape), fmt="%.6g")
    np.savetxt(tmp_path / "z.txt", mats["tf"] * rng.uniform(1.1, 1.3, mats["tf"].shape), fmt="%.6g")
    path = _wrap(tmp_path, "c.xml", ["-a", "kf", "-s", "Visible", "-tf", "tf.txt", "-s", "CIE-X", "-tf", "x.txt",
                                     "-s", "CIE-Z", "-tf", "z.txt"])
    _assert_as_checkbsdf(path)
    sd = read_bsdf(path)
    assert sd.color and sd.tb.chroma is not None and "t_lamb_back" in sd.lamb_xy


def test_patch_index_and_ohm():
    """fo_getndx at each Klems Full patch's centre is that patch, the projected solid angles sum to pi, and
    directions below the surface have none."""
    b = KLEMS["lbnl/klems full"]
    ohm = b.ohm()
    assert ohm.sum() == pytest.approx(math.pi, rel=1e-12)
    lat = b.lat_of()
    k = np.arange(b.nangles) - b.first()[lat]
    t0, t1 = np.radians(np.asarray(b.tmin)[lat]), np.radians(np.asarray(b.tmin)[lat + 1])
    pol = 0.5 * (t0 + t1)
    azi = 2 * np.pi * k / np.asarray(b.nphis)[lat]
    v = np.stack([np.sin(pol) * np.cos(azi), np.sin(pol) * np.sin(azi), np.cos(pol)], axis=-1)
    assert np.array_equal(b.index(v), np.arange(b.nangles))
    assert np.all(b.index(v * [1, 1, -1]) == -1)


@pytest.fixture(scope="module")
def trees(tmp_path_factory):
    d = tmp_path_factory.mktemp("trees")
    make_trees(d)
    return d


@pytest.mark.parametrize("name", ["gloss3", "aniso4", "col3", "col4"])
def test_tensor_trees_as_checkbsdf(trees, name):
    """Tensor trees (SDloadTre): each side's Lambertian part (subtract_min_Y; in colour subtract_min_RGB), the
    largest directional-hemispherical value and the smallest leaf (get_extrema) as checkBSDF reports them; col3's
    colour lost with its diffuse part, col4's kept (checkBSDF's "Color")."""
    _assert_as_checkbsdf(trees / f"{name}.xml")
    sd = read_bsdf(trees / f"{name}.xml")
    comps = [getattr(sd, s) for s in ("rf", "rb", "tf", "tb") if getattr(sd, s) is not None]
    assert len(comps) == 2 and all(c.nd == int(name[-1]) for c in comps)
    if name == "col3":
        assert all(c.u is None and c.fixed_xy is not None for c in comps)


def test_tree_averages_and_distributions(trees):
    """The loader's vectorized box averages are avg_box's (SDavgTreBox, ported as it is), on boxes that are the
    leaves of another tree and on random dyadic boxes; each incident cell's distribution covers the outgoing
    square once, its cTotal pi times the sum of value times leaf area there, the cells' leaves as lookup finds
    them."""
    sd = read_bsdf(trees / "col4.xml")
    t = sd.rb
    lo, size, _ = leaves(t.u, 4)
    want = [avg_box(t.y, lo[k], lo[k] + size[k]) for k in range(len(size))]
    np.testing.assert_allclose(box_averages(t.y, 4, lo, size), want, rtol=1e-9, atol=1e-12)
    rng = np.random.default_rng(3)
    w = 2.0 ** -rng.integers(1, 5, 200)
    blo = np.floor(rng.random((200, 4)) / w[:, None]) * w[:, None]
    want = [avg_box(t.y, blo[k], blo[k] + w[k]) for k in range(200)]
    np.testing.assert_allclose(box_averages(t.y, 4, blo, w), want, rtol=1e-9, atol=1e-12)
    ylo, ysize, yval = t.leaves()
    for rev in (False, True):
        nodes, dists, cum, entries = t.distributions(rev)
        for first, count, ctotal, wmin, wmax in dists[::17]:
            e = entries[int(first):int(first) + int(count)]
            assert (ysize[e] ** 2).sum() == pytest.approx(1.0)
            assert ctotal == pytest.approx(np.pi * (yval[e] * ysize[e] ** 2).sum(), rel=1e-9)
            assert (wmin, wmax) == (ysize[e].min(), ysize[e].max())
            assert np.all(np.diff(cum[int(first):int(first) + int(count)]) >= 0.0)
    for k in rng.integers(0, len(yval), 50):
        v, corner, width = lookup(t.y, ylo[k] + 0.5 * ysize[k])
        assert v == yval[k] and width == ysize[k] and np.allclose(corner, ylo[k])


@pytest.mark.parametrize("change,message", [
    (("{ 5.000001e-02 }", "{ 5.000001e-02 0.1 0.2 }"), "Illegal value count in tensor tree"),
    (("LBNL/Shirley-Chiu", "LBNL/Klems Full"), "Unsupported angle basis"),
    (("</ScatteringData>", "}</ScatteringData>"), "Extra characters at end of ScatteringData"),
    (("{ 5.000001e-02 }", "{ 5.000001e-02x }"), "Missing '}' in tensor tree"),
    (("{ 5.000001e-02 }", "{ 5.000001e-02 } }"), "Missing '{' in tensor tree"),
], ids=["count", "basis", "extra", "junk", "brace"])
def test_bad_trees(trees, tmp_path, change, message):
    """libBSDF's messages for broken tensor trees (the first occurrence of each change is in gloss3.xml's first
    tree)."""
    path = tmp_path / "bad.xml"
    path.write_text((trees / "gloss3.xml").read_text().replace(*change, 1))
    with pytest.raises(RadError, match=re.escape(message)):
        read_bsdf(path)


@pytest.mark.parametrize("text,message", [
    ("<WindowElement><FileType>Other</FileType></WindowElement>", "wrong FileType"),
    ("<Other/>", "top level node not 'WindowElement'"),
    ("<WindowElement><Optical></Optical></WindowElement>", "no optical layers"),
    ("<WindowElement><Optical><Layer><DataDefinition><IncidentDataStructure>Other</IncidentDataStructure>"
     "</DataDefinition></Layer></Optical></WindowElement>", "unsupported IncidentDataStructure"),
    ("<WindowElement", "BSDF"),
])
def test_bad_files(tmp_path, text, message):
    path = tmp_path / "bad.xml"
    path.write_text(text)
    with pytest.raises(RadError, match=re.escape(message)):
        read_bsdf(path)


def test_truncated_data(tmp_path):
    _matrices(tmp_path, "lbnl/klems full", 4)
    text = open(_wrap(tmp_path, "w.xml", ["-a", "kf", "-rf", "rf.txt"])).read()
    cut = re.sub(r"(<ScatteringData>)(.*?)(</ScatteringData>)", lambda m: m.group(1) + m.group(2)[:500] + m.group(3),
                 text, flags=re.S)
    path = tmp_path / "cut.xml"
    path.write_text(cut)
    with pytest.raises(RadError, match="Bad/missing BSDF ScatteringData"):
        read_bsdf(path)
    assert "Cannot open" in str(pytest.raises(RadError, read_bsdf, tmp_path / "none.xml").value)

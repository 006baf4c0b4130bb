"""XML BSDF files (WINDOW 6 and genBSDF) with Klems matrix data, read as Radiance's libBSDF reads them
(common/bsdf.c SDloadFile, common/bsdf_m.c SDloadMtx and its angle bases).

``read_bsdf(path)`` returns a ``BSDF``: up to four scattering matrices, each the BSDF (1/sr) from an incident
to an outgoing Klems patch with its minimum (its diffuse part) taken out as Radiance's extract_diffuse does,
and the four Lambertian parts.  Front and back follow Radiance, the reverse of WINDOW 6's names ("Reflection
Back" is the front reflection, rf).  Where CIE-X and CIE-Z blocks are given, each value has a chromaticity (in 16
bits, dithered, as libBSDF encodes it) and the diffuse parts are taken out per sharpened primary, as subtract_min
does.  Tensor-tree files (TensorTree3, TensorTree4) are read by radparse/bsdf_tree.py into the same ``BSDF``.

The matrix arithmetic that Radiance's renderer asks of these (patch indices, projected solid angles, values,
cumulative distributions) is in numpy here, for the compiler's tables and for tests; the renderer evaluates
the same on the device (rpict_gpu/materials/bsdf.py).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

from .colour import rgb2xyz_matrix
from .errors import RadError

FTINY = 1e-6


@dataclass
class AngleBasis:
    """An angle basis (bsdf_m.h ANGLE_BASIS): latitudes from ``tmin[k]`` to ``tmin[k + 1]`` degrees of polar
    angle, each split into ``nphis[k]`` patches of azimuth, the first centred on azimuth 0."""
    name: str
    tmin: list[float]           # len(nphis) + 1, the last 90
    nphis: list[int]

    @property
    def nangles(self) -> int:
        return int(sum(self.nphis))

    def first(self) -> np.ndarray:
        """The index of each latitude's first patch."""
        return np.r_[0, np.cumsum(self.nphis)[:-1]].astype(np.int64)

    def lat_of(self) -> np.ndarray:
        """Each patch's latitude."""
        return np.repeat(np.arange(len(self.nphis)), self.nphis)

    def ohm(self) -> np.ndarray:
        """io_getohm: each patch's projected solid angle, pi (cos^2 t0 - cos^2 t1) / nphis."""
        t = np.radians(np.asarray(self.tmin, np.float64))
        per = math.pi * (np.cos(t[:-1]) ** 2 - np.cos(t[1:]) ** 2) / np.asarray(self.nphis, np.float64)
        return per[self.lat_of()]

    def index(self, v) -> np.ndarray:
        """fo_getndx: the patch of each (front, exiting) direction v (..., 3), -1 where v[2] < 0."""
        v = np.asarray(v, np.float64)
        pol = np.degrees(np.arccos(np.clip(v[..., 2], -1.0, 1.0)))
        azi = np.degrees(np.arctan2(v[..., 1], v[..., 0]))
        azi = np.where(azi < 0.0, azi + 360.0, azi)
        tmin = np.asarray(self.tmin[1:-1], np.float64)          # the lower bounds of latitudes 1..
        li = np.searchsorted(tmin, pol, side="right")          # latitudes whose tmin <= pol
        nphis = np.asarray(self.nphis)[li]
        k = (azi / 360.0 * nphis + 0.5).astype(np.int64)
        k = np.where(k >= nphis, 0, k)
        out = self.first()[li] + k
        return np.where((v[..., 2] < 0.0) | (v[..., 2] > 1.00001) | (pol >= self.tmin[-1]), -1, out)


# bsdf_m.c abase_list: the three Klems bases
KLEMS = {b.name.lower(): b for b in (
    AngleBasis("LBNL/Klems Full", [0., 5., 15., 25., 35., 45., 55., 65., 75., 90.], [1, 8, 16, 20, 24, 24, 24, 16, 12]),
    AngleBasis("LBNL/Klems Half", [0., 6.5, 19.5, 32.5, 45.5, 58.5, 71.5, 90.], [1, 8, 12, 16, 20, 12, 8]),
    AngleBasis("LBNL/Klems Quarter", [0., 9., 27., 45., 63., 90.], [1, 8, 12, 12, 8]))}

# how each matrix maps its directions to the basis (bsdf_m.c load_bsdf_data): the sign flips (fi_getndx,
# bi_getndx, fo_getndx, bo_getndx) that take its incident and its outgoing direction to a front exiting one
SIDES = {"tf": ("fi", "bo"), "tb": ("bi", "fo"), "rf": ("fi", "fo"), "rb": ("bi", "bo")}
# WINDOW 6's names, the reverse of Radiance's front and back
DIRECTIONS = {"transmission front": "tb", "transmission back": "tf", "reflection front": "rb",
              "reflection back": "rf"}


@dataclass
class Matrix:
    """One scattering matrix (an SDMat of an SDSpectralDF): ``value[o, i]`` is the BSDF from incident patch i of
    ``inc`` to outgoing patch o of ``out`` less the diffuse minimum, ``raw[o, i]`` the same before mBSDF_color's
    position-specific perturbation (what the cumulative distributions use)."""
    side: str                   # rf, rb, tf or tb
    inc: AngleBasis
    out: AngleBasis
    raw: np.ndarray             # (nout, ninc)
    max_hemi: float = 0.0       # the largest hemispherical sum of an incident patch (maxHemi)
    min_proj_sa: float = math.pi    # the smallest patch (minProjSA)
    chroma: np.ndarray | None = None    # (nout, ninc, 2): each value's CIE (x, y), where CIE-X and CIE-Z are given

    @property
    def value(self) -> np.ndarray:
        return self.raw * perturbation(*self.raw.shape)

    def rgb(self) -> np.ndarray:
        """(nout, ninc, 3): each value (perturbed) in Radiance's RGB, not clipped to its gamut (the renderer clips
        the sums and samples it makes of them, as ccy2rgb does those); grey without a chromaticity."""
        v = self.value
        if self.chroma is None:
            return np.repeat(v[..., None], 3, axis=-1)
        return ccy2rgb(self.chroma, v, clip=False)


@dataclass
class BSDF:
    """A BSDF file's data (SDData): the matrices that remain (None: none, or insignificant) and the Lambertian
    parts (cieY, a hemispherical reflectance or transmittance) Radiance adds to them."""
    path: str
    rf: Matrix | None = None
    rb: Matrix | None = None
    tf: Matrix | None = None
    tb: Matrix | None = None
    r_lamb_front: float = 0.0
    r_lamb_back: float = 0.0
    t_lamb_front: float = 0.0
    t_lamb_back: float = 0.0
    lamb_xy: dict = field(default_factory=dict)     # the Lambertian parts' CIE (x, y) by name ("r_lamb_front"..;
                                                    # absent: grey)
    color: bool = False         # CIE-X and CIE-Z data were given (tensor trees: CIE-u and CIE-v trees remain)
    notes: list[str] = field(default_factory=list)

    def lamb_rgb(self, name: str) -> np.ndarray:
        """A Lambertian part (``name``: r_lamb_front, r_lamb_back, t_lamb_front, t_lamb_back) in Radiance's RGB."""
        y = getattr(self, name)
        xy = self.lamb_xy.get(name)
        if xy is None:
            return np.full(3, y)
        return ccy2rgb(np.asarray(xy, np.float64), np.asarray(y, np.float64))


# ccolor.c's sharpened RGB; Radiance's RGB (radparse.colour)
XYZ_TO_SHARP = np.array([[1.2694, -0.0988, -0.1706], [-0.8364, 1.8006, 0.0357], [0.0297, -0.0315, 1.0018]])
XYZ_FROM_SHARP = np.array([[0.8156, 0.0472, 0.1372], [0.3791, 0.5769, 0.0440], [-0.0123, 0.0167, 0.9955]])


XYZ_TO_RGB = np.linalg.inv(rgb2xyz_matrix())


def ccy2rgb(xy: np.ndarray, y: np.ndarray, clip: bool = True) -> np.ndarray:
    """ccyrgb.c ccy2rgb: chromaticities (..., 2) and Y (...) in Radiance's RGB (..., 3), cie_rgb's gamut clip
    (clipgamut, lower: a negative brightness black, negative channels drawn toward the equal grey) unless not
    ``clip``."""
    xy = np.asarray(xy, np.float64)
    y = np.asarray(y, np.float64)
    d = xy[..., 0] / xy[..., 1]
    xyz = np.stack([d * y, y, (1.0 / xy[..., 1] - d - 1.0) * y], axis=-1)
    rgb = xyz @ XYZ_TO_RGB.T
    if not clip:
        return rgb
    grey = np.maximum(y, 0.0)[..., None]             # clipgamut: brt is Y; lower 0, upper 1
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(rgb < 0.0, (0.0 - grey) / (rgb - grey), 1.0)
    vv = np.minimum(1.0, np.nan_to_num(v, nan=1.0).min(axis=-1, keepdims=True))
    out = grey + vv * (rgb - grey)
    return np.where((y < 0.0)[..., None], 0.0, out)


_UV_NORMF = 410.0


def _quantize_chroma(xy: np.ndarray, rng) -> np.ndarray:
    """c_encodeChroma then c_decodeChroma: (x, y) through 8 bits each of u' and v', dithered (frandom; here a
    seeded generator, so the same file reads the same)."""
    x, y = xy[..., 0], xy[..., 1]
    df = _UV_NORMF / (-2.0 * x + 12.0 * y + 3.0)
    ub = np.clip(np.floor(4.0 * x * df + rng.random(x.shape)), 0, 255)
    vb = np.clip(np.floor(9.0 * y * df + rng.random(x.shape)), 0, 255)
    up, vp = ub / _UV_NORMF, vb / _UV_NORMF
    d = 1.0 / (6.0 * up - 16.0 * vp + 12.0)
    return np.stack([9.0 * up * d, 4.0 * vp * d], axis=-1)


def _from_sharp(rgb: np.ndarray):
    """c_fromSharpRGB: (Y, (x, y)) of sharpened RGB (..., 3); grey where Y <= 1e-6."""
    xyz = rgb @ XYZ_FROM_SHARP.T
    s = xyz.sum(axis=-1)
    ok = xyz[..., 1] > 1e-6
    with np.errstate(divide="ignore", invalid="ignore"):
        xy = np.where(ok[..., None], xyz[..., :2] / s[..., None], 1.0 / 3.0)
    return xyz[..., 1], xy


def _sharp_coef(m: "Matrix") -> np.ndarray:
    """mBSDF_color in colour: each perturbed value's Y parts of the three sharpened primaries (their sum the
    value)."""
    v = m.value
    x, yc = m.chroma[..., 0], m.chroma[..., 1]
    xyz = np.stack([x / yc * v, v, (1.0 - x - yc) / yc * v], axis=-1)
    return (xyz @ XYZ_TO_SHARP.T) * XYZ_FROM_SHARP[1]


def perturbation(nout: int, ninc: int) -> np.ndarray:
    """mBSDF_color's position-specific perturbation of value[o, i]: 1 + 6e-4 (d - 1/2), d the fraction of
    2 ninc / (i + .22545) + 4 nout / (o + .70281)."""
    o = np.arange(nout, dtype=np.float64)[:, None]
    i = np.arange(ninc, dtype=np.float64)[None, :]
    d = 2 * ninc / (i + .22545) + 4 * nout / (o + .70281)
    d -= np.floor(d)
    return 1.0 + 6e-4 * (d - 0.5)


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _child(e, name: str):
    """ezxml_child: the first child of that name (namespaces ignored)."""
    if e is None:
        return None
    for c in e:
        if _local(c.tag) == name:
            return c
    return None


def _children(e, name: str) -> list:
    return [] if e is None else [c for c in e if _local(c.tag) == name]


def _txt(e) -> str:
    return "" if e is None or e.text is None else e.text.strip()


def _load_basis(wab, bases: dict, where: str) -> None:
    """load_angle_basis: a basis the file defines, unless one of that name is known."""
    name = _txt(_child(wab, "AngleBasisName"))
    if not name or name.lower() in bases:
        return
    tmin = [0.0]
    nphis = []
    for k, wbb in enumerate(_children(wab, "AngleBasisBlock")):
        bounds = _child(wbb, "ThetaBounds")
        upper = float(_txt(_child(bounds, "UpperTheta")) or 0)
        if k and abs(float(_txt(_child(bounds, "LowerTheta")) or 0) / tmin[k] - 1.0) > 1e-6:
            raise RadError(f"Theta values disagree in '{name}'", where)
        n = int(float(_txt(_child(wbb, "nPhis")) or 0))
        if n <= 0 or (n == 1 and tmin[k] > FTINY):
            raise RadError(f"Illegal phi count in '{name}'", where)
        tmin.append(upper)
        nphis.append(n)
    bases[name.lower()] = AngleBasis(name, tmin, nphis)


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _scattering(wdb, n: int, name: str, where: str) -> np.ndarray:
    """The ScatteringData's n values (separated by white space or commas), negative ones as 0."""
    text = _txt(_child(wdb, "ScatteringData"))
    if not text:
        raise RadError(f"Missing BSDF ScatteringData in '{name}'", where)
    vals = [float(t) for t in _NUMBER.findall(text)[:n]]
    if len(vals) < n:
        raise RadError(f"Bad/missing BSDF ScatteringData in '{name}'", where)
    return np.maximum(np.asarray(vals, np.float64), 0.0)


def _extrema(m: Matrix) -> None:
    """get_extrema: the smallest patch and the largest hemispherical sum."""
    out_ohm = m.out.ohm()
    m.min_proj_sa = min(math.pi, float(out_ohm.min()))
    m.max_hemi = max(0.0, float((out_ohm[:, None] * m.raw).sum(axis=0).max()))
    if m.inc is not m.out:
        m.min_proj_sa = min(m.min_proj_sa, float(m.inc.ohm().min()))


def _extract_diffuse(m: Matrix | None) -> tuple[float, tuple | None]:
    """extract_diffuse: subtract the smallest (perturbed) value from the matrix where it is above .01 / pi,
    returning it times pi (the Lambertian part) and lowering max_hemi by as much.  In colour (subtract_min with
    chromaticities), the smallest Y part of each sharpened primary: their sum the Lambertian part and their mix its
    colour, each value's chromaticity that of what remains.  Returns (the part, its (x, y) or None for grey)."""
    if m is None:
        return 0.0, None
    if m.chroma is None:
        ymin = float(m.value.min())
        if ymin <= .01 / math.pi:
            return 0.0, None
        m.raw = m.raw - ymin
        m.max_hemi -= math.pi * ymin
        return math.pi * ymin, None
    coef = _sharp_coef(m)
    cmin = coef.reshape(-1, 3).min(axis=0)
    ymin = float(cmin.sum())
    if ymin <= .01 / math.pi:
        return 0.0, None
    left_y, left_xy = _from_sharp((coef - cmin) / XYZ_FROM_SHARP[1])
    m.chroma = np.where((left_y > 1e-5)[..., None], _quantize_chroma(left_xy, np.random.default_rng(2)), m.chroma)
    m.raw = m.raw - ymin
    m.max_hemi -= math.pi * ymin
    return math.pi * ymin, tuple(_from_sharp(cmin / XYZ_FROM_SHARP[1])[1])


def read_bsdf(path: str) -> BSDF:
    """SDloadFile for Klems matrix data: the file's layer, its angle bases and its Visible matrices (CIE-X and
    CIE-Z noted), the diffuse parts extracted, matrices whose max_hemi is at most .001 dropped.  Errors are
    libBSDF's messages, as ``RadError`` with ``path`` as the place."""
    where = str(path)
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise RadError(f'Cannot open BSDF "{path}"', None) from None
    except (ET.ParseError, OSError) as e:
        raise RadError(f'BSDF "{path}" {e}', None) from None
    if _local(root.tag) != "WindowElement":
        raise RadError(f"BSDF \"{path}\": top level node not 'WindowElement'", where)
    ftype = _child(root, "FileType")
    if ftype is not None and _txt(ftype) != "BSDF":
        raise RadError(f"XML \"{path}\": wrong FileType (must be 'BSDF')", where)
    layer = _child(_child(root, "Optical"), "Layer")
    if layer is None:
        raise RadError(f'BSDF "{path}": no optical layers', where)
    ddef = _child(layer, "DataDefinition")
    structure = _txt(_child(ddef, "IncidentDataStructure"))
    sd = BSDF(str(path))
    if structure.lower() in ("tensortree3", "tensortree4"):
        from .bsdf_tree import extract_diffuse, load_tree
        load_tree(layer, sd, int(structure[-1]), str(path), where)
        _lambertian(sd, extract_diffuse)
        sd.color = any(getattr(sd, s) is not None and getattr(sd, s).u is not None for s in ("rf", "rb", "tf", "tb"))
        return sd
    if not structure:
        raise RadError(f'BSDF "{path}": missing IncidentDataStructure', where)
    if structure.lower() not in ("rows", "columns"):
        raise RadError(f'BSDF "{path}": unsupported IncidentDataStructure', where)
    rows = structure.lower() == "rows"
    bases = dict(KLEMS)
    for wab in _children(ddef, "AngleBasis"):
        _load_basis(wab, bases, where)
    tristim = {}                                # (wavelength, side) -> the CIE-X and CIE-Z matrices
    for wld in _children(layer, "WavelengthData"):
        wl = _txt(_child(wld, "Wavelength")).lower()
        if wl not in ("visible", "cie-x", "cie-z"):
            continue
        for wdb in _children(wld, "WavelengthDataBlock"):
            side = DIRECTIONS.get(_txt(_child(wdb, "WavelengthDataDirection")).lower())
            if side is None:
                continue                        # (load_bsdf_data's RC_FAIL: skipped)
            cols = _txt(_child(wdb, "ColumnAngleBasis"))
            rws = _txt(_child(wdb, "RowAngleBasis"))
            if not cols:
                raise RadError(f"Missing column basis for BSDF '{path}'", where)
            if cols.lower() not in bases:
                raise RadError(f"Undefined ColumnAngleBasis '{cols}'", where)
            if not rws:
                raise RadError(f"Missing row basis for BSDF '{path}'", where)
            if rws.lower() not in bases:
                raise RadError(f"Undefined RowAngleBasis '{rws}'", where)
            inc, out = bases[cols.lower()], bases[rws.lower()]
            vals = _scattering(wdb, inc.nangles * out.nangles, path, where)
            raw = vals.reshape(inc.nangles, out.nangles).T if rows else vals.reshape(out.nangles, inc.nangles)
            if wl != "visible":
                tristim[(wl, side)] = np.ascontiguousarray(raw)
                continue
            m = Matrix(side, inc, out, np.ascontiguousarray(raw))
            _extrema(m)
            setattr(sd, side, m)
    for side in ("rf", "rb", "tf", "tb"):       # encode_chroma: each value's chromaticity from X, Y and Z
        m = getattr(sd, side)
        x, z = tristim.get(("cie-x", side)), tristim.get(("cie-z", side))
        if m is None or x is None or z is None or x.shape != m.raw.shape or z.shape != m.raw.shape:
            continue
        total = x + m.raw + z
        with np.errstate(divide="ignore", invalid="ignore"):
            xy = np.where((total > 0.0)[..., None], np.stack([x, m.raw], axis=-1) / total[..., None], 1.0 / 3.0)
        m.chroma = _quantize_chroma(xy, np.random.default_rng(1))
        sd.color = True
    _lambertian(sd, _extract_diffuse)
    return sd


def _lambertian(sd: BSDF, extract) -> None:
    """SDloadMtx's and SDloadTre's end: each side's diffuse part extracted (``extract``: Klems or tree), a missing
    transmission's taken from the other, then (SDloadFile) components whose max_hemi is at most .001 dropped."""
    lamb = {}
    for name, side in (("r_lamb_front", "rf"), ("r_lamb_back", "rb"), ("t_lamb_front", "tf"),
                       ("t_lamb_back", "tb")):
        if side != "tb" or sd.tb is not None:
            lamb[name] = extract(getattr(sd, side))
    if sd.tb is None:
        lamb["t_lamb_back"] = lamb["t_lamb_front"]
    elif sd.tf is None:
        lamb["t_lamb_front"] = lamb["t_lamb_back"]
    for name, (y, xy) in lamb.items():
        setattr(sd, name, y)
        if xy is not None:
            sd.lamb_xy[name] = xy
    for side in ("rf", "rb", "tf", "tb"):         # insignificant components
        m = getattr(sd, side)
        if m is not None and m.max_hemi <= .001:
            setattr(sd, side, None)

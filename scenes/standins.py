"""The large binary files of Radiance's test scenes, made at run time with the real Radiance tools.

The repository keeps the scenes' text files (scenes/); their large binaries are not kept.  Each one is
replaced by a stand-in of the same name and kind that exercises the same code paths:

| file | original | stand-in |
|---|---|---|
| radiance-test/porsche.octf | a frozen octree of a car: 10,413 smoothed triangles (texfunc tmesh.cal), plastic, metal, glass and a mixfunc | ``oconv -f grey_metal.mat porsche.mat porsche.rad``, the same command, of a car made here and converted by real obj2rad: the same materials, each triangle smoothed |
| radiance-test/woman.rtm | a triangle mesh, ``obj2mesh -a woman.mat``: 49,667 triangles with normals and uv, 21 materials | a figure made here (a lathed body, head, arms and legs) with normals, uv and six materials, by real ``obj2mesh -a woman.mat`` |
| radiance-test/vase.rtm | (not shipped) | real obj2mesh of radiance-test's cab.obj |
| radiance-test/flower.hdr | a photograph | a picture made by real pcomb |
| radiance-test/sawtooth.dat | genBSDF's 16^4 Shirley-Chiu table | a table of the same shape from an analytic lobe |

:func:`scene_tree` returns a folder holding scenes/ and the stand-ins, made once for each content of scenes/
under the temporary folder (safe when several processes ask at once).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def radiance_env() -> dict:
    """The environment of real Radiance (pyradiance's binaries): its bin/ on PATH, '.' and its lib/ on RAYPATH."""
    import pyradiance
    base = Path(pyradiance.__file__).resolve().parent
    env = dict(os.environ)
    env["PATH"] = f"{base / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["RAYPATH"] = os.pathsep.join([".", str(base / "lib")])
    return env


def _run(cmd: list, cwd: Path, stdin: bytes | None = None) -> bytes:
    return subprocess.run(cmd, cwd=cwd, input=stdin, capture_output=True, check=True, env=radiance_env()).stdout


# ---------------------------------------------------------------------------------------------------------------
# OBJ surfaces: a grid of (u, v) mapped to points and normals, with its own material
# ---------------------------------------------------------------------------------------------------------------

class Obj:
    """An OBJ file being written: vertices with normals and uv, quads split into triangles by group."""

    def __init__(self):
        self.lines: list[str] = []
        self.nv = 0

    def surface(self, material: str, pos, nor, nu: int, nv: int, u=(0.0, 1.0), v=(0.0, 1.0)) -> None:
        """pos(u, v) and nor(u, v) over an nu x nv grid of quads, numpy-vectorised."""
        uu, vv = np.meshgrid(np.linspace(*u, nu + 1), np.linspace(*v, nv + 1), indexing="ij")
        p, n = np.asarray(pos(uu, vv)), np.asarray(nor(uu, vv))
        n = n / np.maximum(np.linalg.norm(n, axis=0), 1e-12)
        p, n = p.reshape(3, -1).T, n.reshape(3, -1).T
        t = np.column_stack([uu.ravel(), vv.ravel()])
        self.lines += [f"v {a:.7g} {b:.7g} {c:.7g}" for a, b, c in p]
        self.lines += [f"vn {a:.6f} {b:.6f} {c:.6f}" for a, b, c in n]
        self.lines += [f"vt {a:.6f} {b:.6f}" for a, b in t]
        self.lines.append(f"usemtl {material}")
        for i in range(nu):
            for j in range(nv):
                q = [i * (nv + 1) + j, (i + 1) * (nv + 1) + j, (i + 1) * (nv + 1) + j + 1, i * (nv + 1) + j + 1]
                for tri in ((q[0], q[1], q[2]), (q[0], q[2], q[3])):
                    a, b, c = p[list(tri)]
                    if np.linalg.norm(np.cross(b - a, c - a)) > 1e-12:      # not where a pole closes the grid
                        self.lines.append("f " + " ".join(f"{self.nv + t + 1}/{self.nv + t + 1}/{self.nv + t + 1}"
                                                          for t in tri))
        self.nv += (nu + 1) * (nv + 1)

    def ellipsoid(self, material: str, centre, radii, power: float = 2.0, nu: int = 24, nv: int = 12,
                  v=(0.0, np.pi)) -> None:
        """A superellipsoid |x/a|^p + |y/b|^p + |z/c|^p = 1 (p = 2: an ellipsoid), v the polar range from +y."""
        c, r, e = np.asarray(centre, float)[:, None, None], np.asarray(radii, float)[:, None, None], 2.0 / power

        def sp(x, k):
            return np.sign(x) * np.abs(x) ** k

        def pos(uu, vv):
            d = np.stack([sp(np.sin(vv), e) * sp(np.cos(uu), e), sp(np.cos(vv), e),
                          sp(np.sin(vv), e) * sp(np.sin(uu), e)])
            return c + r * d

        def nor(uu, vv):
            d = np.stack([sp(np.sin(vv), 2 - e) * sp(np.cos(uu), 2 - e), sp(np.cos(vv), 2 - e),
                          sp(np.sin(vv), 2 - e) * sp(np.sin(uu), 2 - e)])
            return d / r + 1e-9
        self.surface(material, pos, nor, nu, nv, u=(0.0, 2 * np.pi), v=v)

    def lathe(self, material: str, base, axis: int, profile, nu: int = 24, nv: int = 16) -> None:
        """A surface of revolution about axis (0, 1, 2) through base: radius profile(t) at height t in [0, 1]
        scaled to profile's own heights (profile returns (height, radius) arrays for t)."""
        base = np.asarray(base, float)[:, None, None]
        o1, o2 = [k for k in range(3) if k != axis]

        def frame(h, r, uu):
            p = np.zeros((3,) + uu.shape)
            p[axis], p[o1], p[o2] = h, r * np.cos(uu), r * np.sin(uu)
            return p

        def pos(uu, vv):
            h, r = profile(vv)
            return base + frame(h, r, uu)

        def nor(uu, vv):
            dv = 1e-4
            h0, r0 = profile(vv - dv)
            h1, r1 = profile(vv + dv)
            dh, dr = h1 - h0, r1 - r0        # the normal of the profile (dh, -dr) in (radial, axial)
            return frame(-dr, dh, uu) + 1e-9
        self.surface(material, pos, nor, nu, nv, u=(0.0, 2 * np.pi), v=(0.0, 1.0))

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


# ---------------------------------------------------------------------------------------------------------------
# the stand-ins
# ---------------------------------------------------------------------------------------------------------------

GREY_METAL_MAT = """# grey metal: a mirror mixed with a rough metal by the angle of incidence
void metal grey_metal_directional_diffuse
0
0
5 .4147 .4314 .4391 .2728 .1401

void metal grey_metal_mirror
0
0
5 1 1 1 1 0

void mixfunc grey_metal
4 grey_metal_mirror grey_metal_directional_diffuse 0.04+0.96*exp(-6*Rdot) .
0
0
"""

PORSCHE_MAT = """# the car's materials
void plastic amber_lens 0 0 5 .7 .5 .05 .05 0
void plastic red_lens 0 0 5 .8 .05 .05 .05 0
void plastic red_paint 0 0 5 .7 .05 .05 .05 0
void plastic dark_mat 0 0 5 .1 .1 .1 0 0
void plastic default_mat 0 0 5 .8 .8 .8 0 0
void plastic white_lens 0 0 5 .7 .7 .7 .05 0
void metal rough_chrome 0 0 5 .75 .75 .75 .95 .08
void plastic rubber 0 0 5 .1 .1 .1 .01 .1
void glass dark_glass 0 0 3 .5 .5 .5
"""


def car_obj() -> str:
    """A car along x, y up, about 14 units long (porsches.rad scales it by .15 and turns y to z): a body of
    red paint, a glass cabin, rubber wheels with grey-metal hubs, chrome bumpers and lenses."""
    o = Obj()
    o.ellipsoid("red_paint", (0, 1.9, 0), (6.8, 1.3, 2.6), power=3.0, nu=48, nv=20)
    o.ellipsoid("dark_glass", (-0.6, 3.0, 0), (2.8, 1.1, 2.0), power=2.5, nu=32, nv=10, v=(0.0, np.pi / 2))
    o.ellipsoid("dark_mat", (0, 1.0, 0), (6.0, 0.3, 2.4), power=4.0, nu=24, nv=6)
    for x in (-4.2, 4.2):
        for z in (-2.3, 2.3):
            o.ellipsoid("rubber", (x, 1.0, z), (1.0, 1.0, 0.45), power=2.5, nu=24, nv=10)
            o.ellipsoid("grey_metal", (x, 1.0, z * 1.2), (0.55, 0.55, 0.12), nu=16, nv=6)
    for x in (-6.7, 6.7):
        o.ellipsoid("rough_chrome", (x, 1.4, 0), (0.25, 0.25, 2.3), nu=12, nv=8)
    for z in (-1.8, 1.8):
        o.ellipsoid("white_lens", (6.4, 2.2, z), (0.3, 0.25, 0.4), nu=12, nv=6)
        o.ellipsoid("red_lens", (-6.5, 2.2, z), (0.25, 0.2, 0.4), nu=12, nv=6)
        o.ellipsoid("amber_lens", (6.2, 1.8, z * 1.25), (0.25, 0.12, 0.2), nu=8, nv=4)
    o.ellipsoid("default_mat", (2.0, 3.05, 0), (0.4, 0.1, 0.2), nu=8, nv=4)
    return o.text()


WOMAN_MAT = """# the figure's materials
void plastic skin:1 0 0 5 .6 .42 .33 0 0
void plastic shirt:5 0 0 5 .2 .3 .6 0 0
void plastic cloth:2 0 0 5 .3 .3 .32 0 0
void plastic hair 0 0 5 .15 .08 .04 .02 .1
void plastic shoe:3 0 0 5 .05 .05 .05 .03 .05
void metal band:2 0 0 5 .8 .6 .2 .9 .05
"""

WOMAN_MATERIALS = ("skin:1", "shirt:5", "cloth:2", "hair", "shoe:3", "band:2")


def figure_obj() -> str:
    """A standing figure about 0.72 units tall, y up, centred on x = z = 0 (mesh.rif scales it by 1.5 and
    turns y to z): legs, a lathed body, arms, a head with hair, shoes, a band at the waist."""
    o = Obj()

    def body(t):
        h = 0.34 + 0.27 * t
        r = 0.085 + 0.03 * np.sin(np.pi * t) - 0.02 * t + 0.015 * np.cos(3 * np.pi * t)
        return h, r
    o.lathe("shirt:5", (0, 0, 0), 1, body, nu=48, nv=40)
    o.ellipsoid("band:2", (0, 0.36, 0), (0.1, 0.012, 0.1), nu=48, nv=6)
    for x in (-0.045, 0.045):
        o.lathe("cloth:2", (x, 0.03, 0), 1, lambda t: (0.32 * t, 0.04 - 0.012 * t * (1 - t)), nu=24, nv=32)
        o.ellipsoid("shoe:3", (x, 0.02, 0.015), (0.035, 0.022, 0.06), nu=20, nv=8)
    for x in (-1, 1):
        o.ellipsoid("skin:1", (x * 0.14, 0.5, 0), (0.025, 0.12, 0.025), nu=20, nv=24)
        o.ellipsoid("skin:1", (x * 0.15, 0.37, 0.01), (0.02, 0.025, 0.02), nu=12, nv=8)
    o.ellipsoid("skin:1", (0, 0.635, 0), (0.03, 0.03, 0.03), nu=16, nv=8)
    o.ellipsoid("skin:1", (0, 0.68, 0.005), (0.045, 0.05, 0.05), nu=32, nv=24)
    o.ellipsoid("hair", (0, 0.69, -0.005), (0.05, 0.045, 0.052), nu=32, nv=12, v=(0.0, 0.55 * np.pi))
    return o.text()


def sawtooth_dat() -> str:
    """A 4-D table on sawtooth.dat's grid (four axes of 16 points over [0, 1], Shirley-Chiu square
    coordinates in and out, as diskcoords.cal gives them): a diffuse base and a lobe about the mirror
    direction, which in square coordinates is (1 - x_in, 1 - y_in)."""
    g = np.linspace(0.0, 1.0, 16)
    xi, yi, xo, yo = np.meshgrid(g, g, g, g, indexing="ij")
    lobe = 0.5 * np.exp(-((xo - (1 - xi)) ** 2 + (yo - (1 - yi)) ** 2) / 0.02)
    table = 0.0007 + 0.02 * (1 - yo) + lobe
    head = "# a stand-in for genBSDF's sawtooth.dat: a diffuse base and a mirror lobe\n4\n" + "0 1 16\n" * 4 + "\n"
    return head + "\n".join(f"{x:.6g}" for x in table.ravel()) + "\n"


FLOWER_EXPR = ("cx=x/96-.5; cy=y/72-.5; r=sqrt(cx*cx+cy*cy); a=atan2(cy,cx);"
               "petal=if(.28+.1*cos(6*a)-r,1,0); core=if(.08-r,1,0);"
               "ro=.05+.9*petal*(1-core)+.8*core; go=.2+.3*(1-petal)+.6*core; bo=.1+.5*petal*(1-core)")


def make_standins(rt: Path) -> None:
    """Writes every stand-in into the radiance-test folder ``rt`` (which holds the scenes' text files)."""
    (rt / "grey_metal.mat").write_text(GREY_METAL_MAT)
    (rt / "porsche.mat").write_text(PORSCHE_MAT)
    (rt / "porsche.obj").write_text(car_obj())
    (rt / "porsche.rad").write_bytes(_run(["obj2rad", "porsche.obj"], rt))
    (rt / "porsche.octf").write_bytes(_run(["oconv", "-f", "grey_metal.mat", "porsche.mat", "porsche.rad"], rt))
    (rt / "woman.mat").write_text(WOMAN_MAT)
    (rt / "woman.obj").write_text(figure_obj())
    (rt / "woman.rtm").write_bytes(_run(["obj2mesh", "-a", "woman.mat"], rt, stdin=(rt / "woman.obj").read_bytes()))
    (rt / "vase.rtm").write_bytes(_run(["obj2mesh", "cab.obj"], rt))
    (rt / "flower.hdr").write_bytes(_run(["pcomb", "-x", "96", "-y", "72", "-e", FLOWER_EXPR], rt))
    (rt / "sawtooth.dat").write_text(sawtooth_dat())


def _content_key() -> str:
    h = hashlib.sha256()
    for p in sorted(HERE.rglob("*")):
        if p.is_file() and "__pycache__" not in p.parts:
            h.update(str(p.relative_to(HERE)).encode() + b"\0" + p.read_bytes() + b"\0")
    import pyradiance
    h.update(str(getattr(pyradiance, "__version__", "")).encode())
    return h.hexdigest()[:16]


def scene_tree() -> Path:
    """A folder of scenes/ with the stand-ins, made once for this content of scenes/ and reused after."""
    dest = Path(tempfile.gettempdir()) / f"rpict-gpu-scenes-{_content_key()}"
    if (dest / ".complete").exists():
        return dest
    work = Path(tempfile.mkdtemp(prefix="rpict-gpu-scenes-", dir=tempfile.gettempdir()))
    try:
        tree = work / "scenes"
        shutil.copytree(HERE, tree, ignore=shutil.ignore_patterns("__pycache__", "*.py"))
        make_standins(tree / "radiance-test")
        (tree / ".complete").write_text("")
        try:
            os.rename(tree, dest)
        except OSError:               # another process made it first
            if not (dest / ".complete").exists():
                raise
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return dest


if __name__ == "__main__":
    print(scene_tree())

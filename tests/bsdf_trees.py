"""Tensor-tree BSDF files for tests, made here by real Radiance (bsdf2ttree, wrapBSDF).

- gloss3.xml: isotropic (TensorTree3, 32 x 32 leaves at the finest), a glossy lobe about the mirror direction
  on a floor, front reflection and transmission;
- aniso4.xml: anisotropic (TensorTree4, 16 per dimension at the finest), reflection and transmission lobes
  stretched along different axes, on floors of their own;
- col4.xml: aniso4.xml's trees with CIE-u and CIE-v trees (WINDOW 6's front: Radiance's back reflection and
  transmission), bluish, in colour throughout;
- col3.xml: gloss3.xml's trees with CIE-u and CIE-v trees, whose colour libBSDF loses with its diffuse part
  (radparse/bsdf_tree.py).
"""

from __future__ import annotations

import re

from radiance_tools import run

GLOSSY = """lobe(ix,iy,iz,ox,oy,oz) = exp(-((ox+ix)^2+(oy+iy)^2)/0.02);
bsdf(ix,iy,iz,ox,oy,oz) = 0.05 + 2*lobe(ix,iy,iz,ox,oy,oz);
"""
ANISO = """rlobe(ix,iy,iz,ox,oy,oz) = exp(-((ox+ix)^2/0.05+(oy+iy)^2/0.005));
tlobe(ix,iy,iz,ox,oy,oz) = exp(-((ox+ix)^2/0.01+(oy+iy)^2/0.08));
bsdf(ix,iy,iz,ox,oy,oz) = if(oz*iz, 0.04 + 1.5*rlobe(ix,iy,iz,ox,oy,oz), 0.03 + 0.8*tlobe(ix,iy,iz,ox,oy,oz));
"""
U3 = "{ {0.17} {0.23} {0.18} {0.20} {0.19} {0.22} {0.20} {0.19} }"
V3 = "{ 0.44 0.47 0.45 0.46 0.44 0.47 0.45 0.46 }"
U4 = "{ " + " ".join("{%s}" % u for u in (.19, .21, .18, .20, .19, .22, .20, .19, .19, .21, .18, .20, .19, .22,
                                          .20, .185)) + " }"
V4 = "{ 0.44 0.47 0.45 0.46 0.44 0.47 0.45 0.46 0.44 0.47 0.45 0.46 0.44 0.47 0.45 0.43 }"


def _trees(xml: bytes) -> dict:
    """Each block's tree text by wrapBSDF's flag for its direction."""
    flag = {"Reflection Back": "rf", "Transmission Back": "tf", "Reflection Front": "rb",
            "Transmission Front": "tb"}
    return {flag[d]: data for d, data in re.findall(
        r"<WavelengthDataDirection>(.*?)</WavelengthDataDirection>.*?<ScatteringData>(.*?)</ScatteringData>",
        xml.decode(), re.S)}


def make_trees(d) -> None:
    """gloss3.xml, aniso4.xml, col3.xml and col4.xml in folder d."""
    (d / "glossy.cal").write_text(GLOSSY)
    (d / "aniso.cal").write_text(ANISO)
    for name, rank, res, cal, u, v in (("gloss3", "3", "5", "glossy.cal", U3, V3),
                                       ("aniso4", "4", "4", "aniso.cal", U4, V4)):
        xml = run(["bsdf2ttree", f"-t{rank}", "-g", res, "-f", cal, "bsdf"], cwd=d)
        (d / f"{name}.xml").write_bytes(xml)
        args = ["-a", f"t{rank}", "-s", "Visible"]
        for side, tree in _trees(xml).items():
            (d / f"{name}-{side}.tt").write_text(tree)
            (d / f"{name}-{side}u.tt").write_text(u)
            (d / f"{name}-{side}v.tt").write_text(v)
            args += [f"-{side}", f"{name}-{side}.tt"]
        for comp in ("u", "v"):
            args += ["-s", f"CIE-{comp}"]
            for side in _trees(xml):
                args += [f"-{side}", f"{name}-{side}{comp}.tt"]
        (d / f"col{rank}.xml").write_bytes(run(["wrapBSDF", *args], cwd=d))

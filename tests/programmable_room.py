"""The room of programmable materials that tests/test_brdf.py (Radiance's m_brdf.c) and tests/test_wgmdf.py
(m_wgmdf.c) render, each from its own view: one scene, so that both compile the same kernels."""

from __future__ import annotations

import shutil

from radiance_tools import SCENES, run

LOBE_CAL = """{ a directional lobe for BRTDfunc: reflection about the perturbed normal, forward scatter through it }
rx = Dx + 2*RdotP*NxP; ry = Dy + 2*RdotP*NyP; rz = Dz + 2*RdotP*NzP;
cr(lx,ly,lz) = lx*rx + ly*ry + lz*rz;
ct(lx,ly,lz) = lx*Dx + ly*Dy + lz*Dz;
lobe(lx,ly,lz,om) = if(lx*NxP+ly*NyP+lz*NzP, if(cr(lx,ly,lz), 2*cr(lx,ly,lz)^30, 0),
		if(ct(lx,ly,lz), .8*ct(lx,ly,lz)^6, 0)) * (1 + om);
lobeb(lx,ly,lz,om) = .5*lobe(lx,ly,lz,om);
"""

BRDF_SCENE = """
void plastic white 0 0 5 .7 .7 .7 0 0
void light bright 0 0 3 20 20 20
!genbox white room 6 6 3 -i
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
bright sphere back_lamp 0 0 4 5.3 4.2 1.4 .12
void plastic red 0 0 5 .7 .1 .1 0 0
red sphere redball 0 0 4 5.2 5 .5 .4
void BRTDfunc brtd_mat
10
	.1 .1 .1+if(Rdot-.8,0,.7)
	.1+if(RdotP-.8,.7,0) .1 .1
	0 0 0
	.
0
9 .3 .3 .3 .3 .1 .1 .25 .25 .25
void BRTDfunc coated
10 .08*CrP .08 .08+.1*NzP .5*abs(Rdot) .6 .6 lobe lobe lobeb lobe.cal
0
9 .02 .03 .04 .02 .02 .02 .1 .1 .1
brtd_mat cylinder cyl 0 0 7 2 3.5 0 2 3.5 1.5 .5
brtd_mat tube ring_tube 0 0 7 3.5 2.6 .3 3.5 3 .3 .3
coated polygon screen 0 0 12 4.5 2 0  4.5 2 2.5  4.5 4.5 2.5  4.5 4.5 0
void plasfunc plasfunc_mat
2 absdf aniso.cal
0
9 .7 .2 .8 .08 .2 .08 0 0 1
void metfunc metfunc_mat
2 absdf aniso.cal
0
9 .1 .7 .3 .9 .1 .03 0 1 0
plasfunc_mat sphere pball 0 0 4 .9 2.6 .45 .45
metfunc_mat sphere mball 0 0 4 3.1 5.1 .4 .4
void plasdata sawtooth_mat
7 noop sawtooth.dat diskcoords.cal sqx_in sqy_in sqx_out sqy_out
0
7 .5 .5 .5 .05 -1 0 0
sawtooth_mat polygon patch 0 0 12 1.6 .9 .005  3.4 .9 .005  3.4 2 .005  1.6 2 .005
void transfunc tfunc_mat
2 absdf aniso.cal
0
11 .9 .9 .9 .05 .8 .9 .1 .02 0 0 1
tfunc_mat polygon pane 0 0 12 .3 5.6 1  1.6 5.6 1  1.6 5.6 2.3  .3 5.6 2.3
bright sphere pane_lamp 0 0 4 .95 5.85 1.65 .08
void transdata cutoff_mat
4 noop tcutoff.dat maxang.cal maxang
0
6 .9 .9 .9 .07 .9 1
cutoff_mat polygon pane2 0 0 12 2.2 5.6 1.2  3.6 5.6 1.2  3.6 5.6 2.5  2.2 5.6 2.5
bright sphere pane2_lamp 0 0 4 2.9 5.85 1.9 .08
"""


# WGMDfunc (m_wgmdf.c: tests/test_wgmdf.py), beside the screen, after radiance-test's gymbal2.rad: a cylinder whose
# reflection is a mirror where Px > 0 and whose transmission has a checked pattern of its own; a tube whose
# mirror is bumped by a texture and whose rough transmission has a pattern; a ball of the main modifier's
# checks with a rough anisotropic reflection of them ("inherit") oriented along x; a pane whose transmission is
# tinted, with a faint mirror (mirror-Fresnel) and diffuse transmission, a lamp behind it; a rough transmitting
# pane ("inherit": its own void modifier for diffuse transmission), a lamp behind it
WGMD_SCENE = """
void colorfunc wchk
6 if(Check(12),.5,.1) if(Check(12),.1,.7) if(Check(12),.4,.9) cylmods.cal -ry 90
0
0
void WGMDfunc wgmd_mirror_tube
19 void if(Px,.08,0) 0 0  wchk .2 0 0  void  0 0 1  cylmods.cal -ry 90 -t 5.3 1 .8
0
9 .01 .01 .01 .05 .2 .05 0 0 0
wgmd_mirror_tube cylinder wcyl 0 0 7 4.9 1 .8  5.7 1 .8  .3
void texfunc wpyr
12 Pyramid_dx(13) Pyramid_dy(13) Pyramid_dz(13) cylmods.cal -s .9 -rx 90 -t 5.3 1.9 .4
0
0
void colorfunc wchk2
12 if(Check(9),.9,.1) .1 if(Check(9),.3,.1) cylmods.cal -s .9 -rx 90 -t 5.3 1.9 .4
0
0
void WGMDfunc wgmd_textured
17 wpyr .08 0 0  wchk2 .2 .02 .02  void  0 0 0  . -t 5.3 1.9 .4
0
9 0 0 0 0 0 0 0 0 0
wgmd_textured tube wtube 0 0 7 5.3 1.7 .4  5.3 2.1 .4  .35
void colorfunc wchk3
10 if(Check(7),.9,.1) .1 if(Check(7),.3,.1) cylmods.cal -s .8 -t 5.3 1 1.9
0
0
wchk3 WGMDfunc wgmd_aniso
17 inherit .3 .12*max(Pz,0)+.02 .04  void 0 0 0  void  1 0 0  . -t 5.3 1 1.9
0
9 .1 .1 .1 .4 .1 .1 0 0 0
wgmd_aniso sphere wball 0 0 4 5.3 1 1.9 .35
void colorfunc tint
4 .9 .6 .3 .
0
0
void WGMDfunc wgmd_pane
13 void .05 0 0  tint .6 0 0  void  0 0 1 .
0
9 0 0 0 0 0 0 .1 .1 .1
wgmd_pane polygon wpane 0 0 12 4.7 .2 2.1  5.9 .2 2.1  5.9 .2 2.9  4.7 .2 2.9
bright sphere wpane_lamp 0 0 4 5.0 .08 2.5 .05
void WGMDfunc wgmd_rough_pane
13 void 0 0 0  void .6 .08 .2  inherit  0 0 1 .
0
9 .05 .05 .05 .05 .05 .05 .1 .05 .05
wgmd_rough_pane polygon wrough 0 0 12 4.7 .2 .3  5.9 .2 .3  5.9 .2 2  4.7 .2 2
bright sphere wrough_lamp 0 0 4 5.6 .08 1 .05
"""

SCENE = BRDF_SCENE + WGMD_SCENE
CAL_FILES = ("aniso.cal", "diskcoords.cal", "maxang.cal", "sawtooth.dat", "tcutoff.dat", "cylmods.cal")


def make_room(d):
    """The room's files and octree in folder ``d``."""
    for f in CAL_FILES:
        shutil.copy(SCENES / "radiance-test" / f, d / f)
    (d / "lobe.cal").write_text(LOBE_CAL)
    (d / "room.rad").write_text(SCENE)
    (d / "room.oct").write_bytes(run(["oconv", "-f", "room.rad"], cwd=d))
    return d

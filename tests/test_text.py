"""brighttext, colortext and mixtext (Radiance's rt/text.c, common/font.c) against real rpict, on Warp's CPU
device, with scenes/fonts/helvet.fnt.

One wall of three panels: a colortext line squeezed (negative spacing), a brighttext line of several words
spaced uniformly, and a brighttext file of three lines spaced proportionally (a tab, runs of spaces), then a
mixtext choosing between a colorfunc and a brightfunc.  Per pixel within radcompare's tolerances and the mean
within 1%: the glyphs' outlines and every spacing rule decide which pixels are foreground."""

from __future__ import annotations

import radcompare
from radiance_tools import LIB, SCENES, rpict_and_ours, run

FONTS = SCENES / "fonts"

SCENE = """
void light bright 0 0 3 60 60 60
bright sphere lamp 0 0 4 0 -2 3 .3
void colortext ctext
3 helvet.fnt . Color
0
16  -1.6 1 2.9   .35 0 0   0 0 -.5   1 .1 .1   .1 .1 1   -.2
void brighttext btext
5 helvet.fnt . Black and white
0
11  -1.9 1 2.2   .25 0 0   0 0 -.4   .05 1
void brighttext ptext
2 helvet.fnt lines.txt
0
12  -1.9 1 1.6   .12 0 0   0 0 -.15   1 .02   .15
void colorfunc redish 4 .9 .2 .2 .
0
0
void brightfunc stripes 2 .5+.5*sin(20*Pz) .
0
0
void mixtext mtext
5 redish stripes helvet.fnt . MIX
0
9  -1.6 1 1   .8 0 0   0 0 -1
ctext plastic wall1 0 0 5 .7 .7 .7 0 0
btext plastic wall2 0 0 5 .7 .7 .7 0 0
ptext plastic wall3 0 0 5 .7 .7 .7 0 0
mtext plastic wall4 0 0 5 .7 .7 .7 0 0
wall1 polygon w1 0 0 12 -2 1 2.4  2 1 2.4  2 1 3.2  -2 1 3.2
wall2 polygon w2 0 0 12 -2 1 1.75  2 1 1.75  2 1 2.4  -2 1 2.4
wall3 polygon w3 0 0 12 -2 1 1  2 1 1  2 1 1.75  -2 1 1.75
wall4 polygon w4 0 0 12 -2 1 0  2 1 0  2 1 1  -2 1 1
void plastic white 0 0 5 .7 .7 .7 0 0
white polygon floor 0 0 12 -4 -4 0  4 -4 0  4 4 0  -4 4 0
"""

LINES = "First line of text,\n\tindented with a tab: proportional\nThird   line  spaced\n"


def test_text_patterns_match_rpict(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("RAYPATH", f".:{FONTS}:{LIB}")
    (tmp_path / "lines.txt").write_text(LINES)
    (tmp_path / "text.rad").write_text(SCENE)
    (tmp_path / "text.oct").write_bytes(run(["oconv", "-f", "text.rad"], cwd=tmp_path, raypath=[FONTS]))
    args = ["-ps", "1", "-pj", "0", "-dj", "0", "-x", "200", "-y", "160", "-vp", "0", "-3", "1.6", "-vd", "0", "1",
            "0", "-vu", "0", "0", "1", "-vh", "75", "-vv", "60"]
    ours, theirs = rpict_and_ours(args, "text.oct", tmp_path, raypath=[FONTS])
    radcompare.assert_matches(ours, theirs)
    # the text is there: the colortext panel has red and blue pixels
    assert (ours[..., 0] > 2 * ours[..., 2]).sum() > 50 and (ours[..., 2] > 2 * ours[..., 0]).sum() > 50

"""Two scenes for the compile-only-what-you-use measurement: one of
polygons, plastic and a polygon light only; one with every feature the
renderer has (all analytic primitives, metal, glow, distant sources,
ring and cylinder sources)."""

ROOM = """
void plastic white 0 0 5 .7 .7 .7 0 0
void plastic grey 0 0 5 .4 .45 .5 .03 .1
void light bright 0 0 3 20 20 20
!genbox white room 6 6 3 -i
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
!genbox grey block 1 1 1 | xform -t 1.5 3.5 0
"""

EVERYTHING = ROOM + """
void metal gold 0 0 5 .8 .6 .2 .9 0
void metal brushed 0 0 5 .7 .7 .7 .9 .1
void glow lamp 0 0 4 15 12 9 4
void light sunlight 0 0 3 5e3 5e3 4.8e3
sunlight source sun 0 0 4 .4 -.3 .8 .53
gold sphere gball 0 0 4 2.3 3.2 .7 .7
white bubble hollow 0 0 4 4.2 3.5 .5 .5
brushed cone kone 0 0 8 1.5 4 0 1.5 4 1 .4 .1
grey cup kup 0 0 8 4.5 1.5 0 4.5 1.5 .8 .1 .4
grey cylinder cyl 0 0 7 2 1.5 0 2 1.5 1.2 .2
white tube tb 0 0 7 4 4.5 0 4 4.5 .8 .3
grey ring rg 0 0 8 3 3 .5 0 0 1 .1 .4
bright ring disc 0 0 8 3 2 2.98 0 0 -1 0 .3
bright cylinder tubelight 0 0 7 1 5.5 2.5 5 5.5 2.5 .04
lamp sphere lampball 0 0 4 3 3 2.3 .15
"""


def feature_scenes() -> dict:
    return {"plastic-only": ROOM, "every-feature": EVERYTHING}

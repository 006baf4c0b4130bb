"""``python -m radparse census FILE...``: what was read, for a user to check.

Prints the object count by type (in otypes.h order), the number of triangles
the polygons became, and the bounding cube: oconv's for .rad input, the
stored one for an octree.  ``--json`` prints one JSON object::

    {"objects": {type: count, ...}, "triangles": n, "cube": [x, y, z, size]}
"""

from __future__ import annotations

import json
import sys

from .errors import RadError


def is_octree(path: str) -> bool:
    """An octree starts with a Radiance header whose FORMAT is Radiance_octree."""
    if path in ("-",) or path.startswith("!"):
        return False
    try:
        with open(path, "rb") as f:
            head = f.read(8192)
    except OSError:
        return False
    if not head.startswith(b"#?"):
        return False
    end = head.find(b"\n\n")
    return b"FORMAT=Radiance_octree" in (head[:end] if end >= 0 else head)


def census(inputs: list[str]) -> dict:
    from .geometry import bounding_cube, triangulate
    from .octree import read_octree
    from .reader import read_scene

    if len(inputs) == 1 and is_octree(inputs[0]):
        oct_ = read_octree(inputs[0])
        scene = oct_.scene
        cube = [*map(float, oct_.cuorg), float(oct_.cusize)]
    else:
        if any(is_octree(p) for p in inputs):
            raise RadError("give one octree, or scene files only")
        scene = read_scene(inputs)
        org, size = bounding_cube(scene)
        cube = [*map(float, org), float(size)]
    tris = triangulate(scene)
    return {"objects": scene.counts(), "triangles": int(len(tris.indices)), "cube": cube}


def main(argv: list[str]) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m radparse census",
                                 description="Count what radparse reads from scene files or an octree.")
    ap.add_argument("files", nargs="+", help="scene files, !commands, - for stdin, or one octree")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    try:
        result = census(args.files)
    except RadError as e:
        sys.stderr.write(f"radparse: fatal - {e}\n")
        return 1
    if args.json:
        print(json.dumps(result))
        return 0
    width = max((len(t) for t in result["objects"]), default=6)
    for t, n in result["objects"].items():
        print(f"{t:<{width}}  {n:>10}")
    print(f"{'objects':<{width}}  {sum(result['objects'].values()):>10}")
    print(f"{'triangles':<{width}}  {result['triangles']:>10}")
    x, y, z, s = result["cube"]
    print(f"cube: {x:.12g} {y:.12g} {z:.12g} {s:.12g}")
    return 0

"""The repository stands alone: no file of tests/, bench/ or examples/ names a folder beside the clone
(the shared folder beside our checkouts, the root's parent) or a folder of one machine (/home/...), since a
user's clone has nothing beside it.  Tests and benchmarks read scenes/ and what they make at run time."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUTSIDE = re.compile(
    r"\.\./shared"                                  # the folder beside our own checkouts
    r"|\.\./\.\./"                                  # two levels up from a folder of the tree: outside it
    r"|parents\[[2-9]\]"                            # the same, from a file of tests/, bench/ or examples/
    r"|(?:ROOT|parents\[[01]\])\.parent\b"          # the repository root's parent
    r"|(?<![\w.])/(?:work|home|Users|mnt|srv|scratch)/\w")   # absolute folders of one machine


def offending_lines(folders=("tests", "bench", "examples")) -> list[str]:
    """'path:line: text' for every line of a text file under ``folders`` that names a path outside the tree."""
    found = []
    for folder in folders:
        for path in sorted((ROOT / folder).rglob("*")):
            if not path.is_file() or path == Path(__file__).resolve():
                continue
            try:
                text = path.read_text()
            except (UnicodeDecodeError, OSError):
                continue                            # pictures, octrees: no paths to read
            for n, line in enumerate(text.splitlines(), 1):
                if OUTSIDE.search(line):
                    found.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    return found


def test_pattern_finds_outside_paths():
    """The pattern catches each way a path outside the tree has been written, and not paths inside it."""
    for bad in ('SHARED = ROOT.parent / "shared" / "scenes"', "see ../" + "shared/scenes/fonts",
                'Path(__file__).resolve().parents[2] / "shared"', "cd /work/shared/scenes/bench",
                "home = '/home/user/radiance'", 'src = "../../radsrc"'):
        assert OUTSIDE.search(bad), bad
    for good in ('ROOT / "scenes" / "fonts"', 'Path(__file__).resolve().parents[1]', 'run(["../lib/p.oct"])',
                 "tmp_path / 'work/x'", "RAYPATH=.:lib"):
        assert not OUTSIDE.search(good), good


def test_no_file_names_a_path_outside_the_repository():
    bad = offending_lines()
    assert not bad, "paths outside the repository:\n" + "\n".join(bad)

"""The regression mode in CI (bench/regress.py): each case of the repository's scenes/ rendered by rpict-gpu on the
CPU device at 32 x 32 against the picture real rpict made once (tests/regress/, remade by
``python bench/regress.py --update``), within the tolerances bench/regress.py states."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
import regress  # noqa: E402


@pytest.mark.parametrize("name", sorted(regress.CASES))
def test_matches_stored_radiance_picture(name, tmp_path):
    r = regress.compare(regress.render_ours(name, tmp_path), regress.stored(name))
    assert r["ok"], f"{name}: {r['why']}"


def test_stored_pictures_are_real_radiance():
    """Every case has its stored picture, made by real rpict with the case's options (its header says so)."""
    from radiance_tools import run
    for name in regress.CASES:
        head = run(["getinfo", str(regress.STORE / f"{name}.hdr")]).decode()
        assert "rpict" in head and "-ps 1 -pj 0 -dj 0 -st 1 -ab 0" in head, (name, head)

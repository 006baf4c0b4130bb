"""Every test runs with the real Radiance on PATH (scene files call genbox,
xform, gensky... in `!` lines, as a user's Radiance would run them)."""

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from radiance_tools import BIN, LIB  # noqa: E402

os.environ["PATH"] = f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"
os.environ.setdefault("RAYPATH", os.pathsep.join([".", str(LIB)]))

# hypothesis: the same examples on every run, so that CI's verdict does not depend on the draw
from hypothesis import settings  # noqa: E402

settings.register_profile("repeatable", derandomize=True)
settings.load_profile("repeatable")


@pytest.fixture(autouse=True, scope="session")
def _warp_precompiled_header():
    """This worker's CPU compiles start from the precompiled header an earlier process made, as the
    command line's do (rpict_gpu.kernel_cache)."""
    import warp as wp

    from rpict_gpu.kernel_cache import share_precompiled_header

    wp.config.log_level = wp.LOG_WARNING
    wp.init()
    share_precompiled_header()

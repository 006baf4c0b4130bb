"""rpict_gpu.kernel_cache: the precompiled header of Warp's builtins that one process's CPU compile made is
kept in the kernel cache, and a later process's compiles start from it (and still compute what they should)."""

import os
import subprocess
import sys

import numpy as np

PROGRAM = r"""
import os
import numpy as np
import warp as wp
from rpict_gpu.kernel_cache import share_precompiled_header

wp.config.log_level = wp.LOG_WARNING
wp.init()
share_precompiled_header()
folder = wp._src.context.runtime.get_clang_pch_dir()
before = sorted(n for n in os.listdir(folder) if n.endswith(".pch"))

@wp.kernel
def twice(a: wp.array(dtype=float)):
    i = wp.tid()
    a[i] = 2.0 * a[i] + SEED

a = wp.array(np.arange(4, dtype=np.float32), device="cpu")
wp.launch(twice, dim=4, inputs=[a], device="cpu")
print(" ".join(before) or "-", *a.numpy())
"""


def test_a_later_process_starts_from_the_precompiled_header(tmp_path):
    env = dict(os.environ, WARP_CACHE_PATH=str(tmp_path / "cache"))
    runs = []
    for k, seed in enumerate((0.5, 1.5)):      # (another kernel each time: the second compiles too)
        program = tmp_path / f"twice{k}.py"
        program.write_text(PROGRAM.replace("SEED", str(seed)))
        p = subprocess.run([sys.executable, str(program)], env=env, capture_output=True, text=True)
        assert p.returncode == 0, p.stderr[-2000:]
        runs.append(p.stdout.split())
        np.testing.assert_allclose([float(v) for v in runs[-1][1:]], 2 * np.arange(4) + seed)
    kept = [os.path.join(root, n) for root, _, names in os.walk(tmp_path / "cache")
            for n in names if n.endswith(".pch")]
    assert len(kept) == 1 and os.path.basename(os.path.dirname(kept[0])).startswith("pch-cpu-"), kept
    assert runs[0][0] == "-"                                # the first made it
    assert runs[1][0] == os.path.basename(kept[0])          # the second found it before compiling

"""The CUDA code the render module compiles to stays small: cold start on a GPU is its NVRTC compile.

Compiled here for sm_90 with the NVRTC that Warp carries (no GPU needed); skipped only where this Warp has
no NVRTC for sm_90.  The budgets are about twice this scene's PTX, at -ab 0 and with the ambient kernels: a
change that inlines the path tracer into more kernels, or multiplies a function's call sites, exceeds them
(docs/benchmarks.md has the sizes and compile times).
"""

from __future__ import annotations

import pytest
import warp as wp

from radiance_tools import run
from radparse.octree import read_octree
from rpict_gpu.compile import compile_scene
from rpict_gpu.render import make_kernel

SCENE = """
void plastic white 0 0 5 .7 .7 .7 0 0
void light bright 0 0 3 20 20 20
!genbox white room 6 6 3 -i
bright polygon panel 0 0 12 2.5 2.5 2.99  2.5 3.5 2.99  3.5 3.5 2.99  3.5 2.5 2.99
white sphere ball 0 0 4 4 2 .5 .5
"""


@pytest.mark.parametrize("extra, budget_kb", [((), 900), (("ambient", "ambcache"), 1800)], ids=["ab0", "ambient"])
def test_render_module_ptx_stays_small(extra, budget_kb, tmp_path):
    (tmp_path / "s.rad").write_text(SCENE)
    (tmp_path / "s.oct").write_bytes(run(["oconv", "-f", "s.rad"], cwd=tmp_path))
    oc = read_octree(str(tmp_path / "s.oct"), load_tree=False)
    comp = compile_scene(oc.scene, "cpu", float(oc.cusize))
    module = make_kernel(frozenset(comp.features | set(extra)))[0].module
    if 90 not in wp.get_cuda_supported_archs():
        pytest.skip("this Warp has no NVRTC for sm_90")     # (Warp's CPU-only builds)
    files = wp.compile_aot_module(module, arch=90, module_dir=str(tmp_path / "aot"), use_ptx=True)
    size = sum(f.stat().st_size for f in files) / 1e3
    assert 50 < size <= budget_kb, f"PTX {size:.0f} kB (budget {budget_kb} kB)"

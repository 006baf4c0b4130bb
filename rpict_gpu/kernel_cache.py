"""Clang's precompiled header of Warp's builtins, kept in Warp's kernel cache for every later process.

Warp compiles a CPU module with clang from a precompiled header of its builtins, which it makes once per
process in a temporary folder (about 2.5-3 s on a 2-core machine, more than a small module's compile) and
throws away at exit (warp/_src/context.py Runtime.get_clang_pch_dir: "Warp does not discover or reuse
directories created by earlier runtime instances").  A render on the CPU whose kernels are not all cached, and
each of the test suite's renders, paid it again.  ``share_precompiled_header`` keeps Warp's per-process
folder but fills it from ``<kernel cache>/pch-cpu-<key>`` before each compile, and copies what clang made
there afterwards (each copy written under another name, then renamed: a reader sees a whole file or none;
the header's name already holds the compile options it was made with).  The key is Warp's install folder
and the time of its native headers, so another installation of the same version makes its own.  Nothing
here is needed for correctness: where the folder cannot be written, Warp's own behaviour stands.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil


def _copy_missing(src: str, dst: str) -> None:
    """The precompiled headers of folder ``src`` that ``dst`` lacks, copied there whole or not at all."""
    try:
        names = [n for n in os.listdir(src) if n.endswith(".pch")]
    except OSError:
        return
    for name in names:
        target = os.path.join(dst, name)
        part = f"{target}.{os.getpid()}.part"
        try:
            if not os.path.exists(target):
                shutil.copyfile(os.path.join(src, name), part)
                os.replace(part, target)
        except OSError:
            try:
                os.remove(part)
            except OSError:
                pass


def share_precompiled_header() -> None:
    """Make Warp's CPU compiles of this process start from the precompiled header of an earlier one (call
    after wp.init(); a second call does nothing)."""
    import warp as wp

    runtime = getattr(getattr(getattr(wp, "_src", None), "context", None), "runtime", None)   # (Warp 1.19's)
    own = getattr(runtime, "get_clang_pch_dir", None)
    if own is None or getattr(runtime, "_shared_pch", None) is not None or not wp.config.use_precompiled_headers:
        return
    home = os.path.dirname(os.path.abspath(wp.__file__))
    try:
        stamp = os.path.getmtime(os.path.join(home, "native", "builtin.h"))
        cache = wp.config.kernel_cache_dir
        if not cache:
            return
    except (OSError, AttributeError):
        return
    key = hashlib.sha1(f"{home}:{stamp}".encode()).hexdigest()[:12]
    shared = os.path.join(cache, f"pch-cpu-{key}")
    made: list[str] = []                    # the folders Warp handed out (one per thread)

    def publish() -> None:
        try:
            os.makedirs(shared, exist_ok=True)
        except OSError:
            return
        for folder in made:
            _copy_missing(folder, shared)

    def pch_dir():
        folder = own()
        if folder is None:
            return folder
        publish()                           # (what the last compile made)
        if folder not in made:
            if not made:                    # after Warp's folder's weakref.finalize hook: runs before it
                atexit.register(publish)
            made.append(folder)
        _copy_missing(shared, folder)
        return folder

    runtime._shared_pch = shared
    runtime.get_clang_pch_dir = pch_dir

"""Work shared among processes on the CPU (-n N where no CUDA device is): Warp runs a CPU kernel on one
thread, so a picture's rows, or a level's records, are split among forked copies of this process, each
with the scene, the cache so far and the loaded kernels as they were at the fork (copy-on-write), as
rtpict splits a picture among rtrace processes.  What each child computes comes back through a pipe."""

from __future__ import annotations

import os
import pickle
import signal
import sys
import traceback
from typing import Any, Callable


def can_fork() -> bool:
    return hasattr(os, "fork") and sys.platform != "win32"


def run_forked(tasks: list[Callable[[], Any]]) -> list[Any]:
    """tasks[0] here, each of the others in a forked child at the same time; their results, in order.
    A child's exception is raised here as a RuntimeError carrying its traceback."""
    children = []
    for task in tasks[1:]:
        rfd, wfd = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:                        # the child: compute, send, and leave without Python's exit handlers
            os.close(rfd)
            code = 0
            try:
                data = pickle.dumps((True, task()), protocol=pickle.HIGHEST_PROTOCOL)
            except BaseException:           # noqa: BLE001 (sent to the parent, which raises it)
                data = pickle.dumps((False, traceback.format_exc()))
                code = 1
            try:
                with os.fdopen(wfd, "wb") as f:
                    f.write(data)
            finally:
                os._exit(code)
        os.close(wfd)
        children.append((pid, rfd))
    try:
        results = [tasks[0]()]
    except BaseException:                   # (an interrupt here: the children are not waited for)
        for pid, _ in children:
            os.kill(pid, signal.SIGKILL)
        raise
    finally:                                # (every child read and reaped, even where ours failed)
        replies = []
        for pid, rfd in children:
            with os.fdopen(rfd, "rb") as f:
                data = f.read()
            os.waitpid(pid, 0)
            replies.append(data)
    for data in replies:
        if not data:
            raise RuntimeError("a rendering process ended without its result")
        ok, value = pickle.loads(data)
        if not ok:
            raise RuntimeError("in a rendering process:\n" + value)
        results.append(value)
    return results

"""Many views over many workers, on one host or several, through Dask's distributed scheduler.

    python -m rpict_gpu.distributed (--local N | --scheduler ADDRESS) [--devices cuda:0,cuda:1] \\
        -S 1 -o frame%03d.hdr [rpict options] octree < views

The views are read as rpict -S reads them (cli._frames: every view line of the standard input changes the
view before it, frames numbered from -S), and each frame becomes one task: rpict-gpu's own command line, run
in a worker as a process of its own with that frame's whole view, so its picture is the one rpict-gpu -S
writes for that frame.  --devices gives each task a device in turn (RPICT_GPU_DEVICES); on several hosts each
host's workers name their own.  Frames share one ambient cache where the command line has -af: every task
reads the file's records and appends its own under the file's lock (ambfile.py, as Radiance's), so a later
task builds only what the earlier ones left uncovered; without -af each frame builds its own cache.

Why Dask and not Ray: dask.distributed is pure Python and pip-installable (the `distributed` extra), its
LocalCluster runs the same code with local worker processes (the tests), and `dask-scheduler` /
`dask-worker` on other hosts need nothing else; Ray would work as well but brings a large native runtime for
what is here a map of independent tasks.
"""

from __future__ import annotations

import os
import subprocess
import sys

PROGNAME = "rpict-gpu"


def _task(args: list[str], view_line: str, seq: int, out: str, device: str | None, cwd: str) -> tuple[int, str]:
    """One frame in a worker: rpict-gpu -S seq with its view on the standard input."""
    env = dict(os.environ)
    if device:
        env["RPICT_GPU_DEVICES"] = device
    p = subprocess.run([sys.executable, "-m", "rpict_gpu", "-S", str(seq), "-o", out, *args], cwd=cwd, env=env,
                       input=view_line.encode(), capture_output=True)
    return p.returncode, p.stderr.decode(errors="replace")


def frame_tasks(argv: list[str]):
    """(frame number, whole view line, output file, the frame before's view options) of each frame -S would
    render, and the command line's words less -S, -o and -r (for the tasks)."""
    from radparse.view import fprintview

    from radparse.errors import RadError

    from .cli import _frame_name, _frames
    from .options import UsageError, parse_args
    try:
        opts, view, _ = parse_args(argv)
    except (UsageError, RadError) as err:
        raise ValueError(str(err)) from None
    if opts.S <= 0 or opts.o is None:
        raise ValueError("-S and -o (a file name with %d) are needed: each frame is a file of its own")
    if opts.r is not None:                      # (never silently different)
        sys.stderr.write(f"{PROGNAME}: warning - {'-ro' if '-ro' in opts.explicit else '-r'} {opts.r} is not "
                         "honoured by distributed frames: a frame whose file exists is kept, the others made whole\n")
    rest, i = [], 0
    while i < len(argv):
        if argv[i] in ("-S", "-o", "-r", "-ro"):  # (-r: a task's frame is skipped where its file exists anyway)
            i += 2
            continue
        rest.append(argv[i])
        i += 1
    tasks = []
    try:
        for v, seq, last in _frames(opts, view):
            # -pm: the frame before as the task's command-line view, toward which the task's own -S frame then
            # blurs (rpict's lastview), as in the whole sequence
            before = fprintview(last).split() if last is not None and opts.pm > 1e-6 else []
            tasks.append((seq, "VIEW=" + fprintview(v) + "\n", _frame_name(opts.o, seq), before))
    except RadError as err:
        raise ValueError(str(err)) from None
    return tasks, rest


def render_frames(client, argv: list[str], devices: list[str] | None = None, cwd: str | None = None) -> int:
    """The frames of ``argv`` (an rpict-gpu -S command line, views on the standard input) rendered as tasks
    of the Dask ``client``; returns the number of frames that failed (their messages on stderr)."""
    tasks, rest = frame_tasks(argv)
    cwd = cwd or os.getcwd()
    futures = [client.submit(_task, [*rest[:-1], *before, *rest[-1:]], line, seq, out,   # (before the octree)
                             devices[k % len(devices)] if devices else None, cwd, pure=False)
               for k, (seq, line, out, before) in enumerate(tasks)]
    failed = 0
    for (seq, _, out, _), (code, err) in zip(tasks, client.gather(futures)):
        for line in err.splitlines():
            if line.startswith(f"{PROGNAME}:") and ("warning" in line or "fatal" in line):
                sys.stderr.write(f"{PROGNAME}: frame {seq}: {line[len(PROGNAME) + 2:]}\n")
        failed += code != 0
    if not tasks:
        sys.stderr.write(f"{PROGNAME}: warning - no output produced\n")
    return failed


def main() -> None:
    argv = sys.argv[1:]
    local, scheduler, devices = None, None, None
    while argv and argv[0] in ("--local", "--scheduler", "--devices"):
        flag, value, argv = argv[0], argv[1], argv[2:]
        if flag == "--local":
            local = int(value)
        elif flag == "--scheduler":
            scheduler = value
        else:
            devices = [d.strip() for d in value.split(",") if d.strip()]
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        sys.stderr.write(f"{PROGNAME}: fatal - Dask is not installed (pip install 'rpict-gpu[distributed]')\n")
        sys.exit(1)
    try:
        if scheduler:
            client = Client(scheduler)
        else:
            client = Client(LocalCluster(n_workers=local or 1, threads_per_worker=1, processes=True,
                                         dashboard_address=":0"))
        with client:
            failed = render_frames(client, argv, devices)
    except ValueError as err:
        sys.stderr.write(f"{PROGNAME}: fatal - {err}\n")
        sys.exit(1)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()

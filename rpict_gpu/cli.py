"""The ``rpict-gpu`` command: rpict's command line, rendered with Warp.

    rpict-gpu [rpict options] [octree]  > picture.hdr

The flow is rpmain.c's: parse and expand the options, read the octree (or
stdin), set the view and the picture size (normaspect), render, and write the
picture with rpict's header.  Bad input gives one line in rpict's style,
``rpict-gpu: fatal - file:line: what`` (exit 1; "system - ", exit 2, for a
file that cannot be found or opened), nothing on stdout, and no output file
clobbered; a signal ("signal - ", exit 3) leaves the scanlines finished by
then, as rpict does.
"""

from __future__ import annotations

import errno
import os
import sys
import time

import numpy as np

from radparse.colour import rgb2xyz_matrix
from radparse.errors import RadError, say
from radparse.view import fprintview, normaspect, view_string, viewaspect

from . import __version__
from .options import STDPRIMS, UsageError, parse_args, print_defaults, printargs, warn_unhonoured

PROGNAME = "rpict-gpu"
RADIANCE_VERSION = "6.0a"
WHTEFFICACY = 179.0        # color.h: luminous efficacy of uniform white light

# Options whose meaning rpict-gpu reproduces.  -dt/-dc: every shadow ray is
# traced (Radiance's estimate at -dt 0, the same expectation).
HONOURED = {
    "-x", "-y", "-pa", "-pj", "-bv", "-dt", "-dc", "-dj", "-ds", "-dr", "-dv", "-ss", "-st", "-av", "-lr",
    "-lw", "-t", "-w", "-o", "-z", "-pRGB", "-pXYZ", "-u", "-g", "-ab", "-aa", "-ar", "-ad", "-as",
    "-aw", "-ai", "-ae", "-aI", "-aE", "-i", "-pd", "-pm", "-pc",
    "-vt", "-vp", "-vd", "-vu", "-vh", "-vv", "-vo", "-va", "-vs", "-vl", "-vf", "-e",
    "-ac", "-an", "-at", "-ax", "-al", "-ag", "-az",       # Accelerad's, for the irradiance cache
    "-au",                                                 # rpict-gpu's: the cache's coverage
    "-af", "-ao", "-S", "-r", "-ro",
    "-n",                           # rtpict's: CUDA devices, or processes on the CPU
    "-me", "-ma", "-mg", "-ms",     # a global medium and mist (-mg and -ms act only in mist)
}
# accepted with a warning of their own (-dp: where the scene has virtual sources)
EVERY_PIXEL = {"-ps", "-pt"}
PRETEST = {"-dp"}


def _folder_refuses(path: str) -> str | None:
    """Why a new file at ``path`` could not be created (strerror), or None: its folder must exist and be
    writable."""
    folder = os.path.dirname(path) or "."
    if not os.path.isdir(folder):
        return os.strerror(errno.ENOENT if not os.path.exists(folder) else errno.ENOTDIR)
    if not os.access(folder, os.W_OK | os.X_OK):
        return os.strerror(errno.EACCES)
    return None


def _unwritable_outputs(opts) -> str | None:
    """rpict's message for the first output that cannot be written (the picture of -o, -z's file, -af's
    ambient file where the cache is used), or None; checked before the scene is read."""
    outputs = []
    if opts.o is not None and opts.S <= 0:
        outputs.append(("output file", opts.o))
    if opts.z and opts.S <= 0:
        outputs.append(("z-file", opts.z))
    for what, path in outputs:
        why = _folder_refuses(path)
        if why is not None:
            return f'cannot open {what} "{path}": {why}'
    if opts.af and opts.ab > 0 and opts.aa > 0 and opts.ad > 0 and not os.path.exists(opts.af):
        why = _folder_refuses(opts.af)
        if why is not None:
            return f'cannot open ambient file "{opts.af}": {why}'
    return None


def _ambfile_writable(path: str) -> bool:
    """Whether -af's file can be appended to; an OSError where it can be
    neither read nor created (setambient's "cannot open ambient file")."""
    try:
        os.close(os.open(path, os.O_RDWR | os.O_CREAT, 0o666))
        return True
    except PermissionError:
        if os.path.isfile(path) and os.access(path, os.R_OK):
            return False
        raise


def _fatal(msg: str, severity: str = "fatal") -> int:
    """rpict's error line and exit status: 1 for a user error ("fatal"), 2 for a system one ("system": a
    file that cannot be found, opened or written), 3 for a signal ("signal")."""
    say(f"{PROGNAME}: {severity} - {msg}")
    return {"system": 2, "signal": 3}.get(severity, 1)


def _warn(opts, msg: str) -> None:
    if opts.w:
        say(f"{PROGNAME}: warning - {msg}")


def _init_warp():
    """wp.init(), less the native library's "Could not find or load the NVIDIA CUDA driver" line: on a
    machine without a GPU the CPU device is what rpict-gpu renders on, and stderr stays as rpict's (-g
    says so where a GPU was asked for).  Whatever else the native init writes to stderr passes through."""
    import tempfile

    import warp as wp
    sys.stderr.flush()
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):      # stderr is not a file (captured): left as it is
        wp.init()
        return
    saved = os.dup(fd)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), fd)
        try:
            wp.init()
        finally:
            sys.stderr.flush()
            os.dup2(saved, fd)
            os.close(saved)
        tmp.seek(0)
        text = tmp.read().decode(errors="replace")
    sys.stderr.write("".join(line for line in text.splitlines(True)
                             if "Could not find or load the NVIDIA CUDA driver" not in line))


def _choose_device(opts):
    import warp as wp

    from .kernel_cache import share_precompiled_header

    wp.config.log_level = wp.LOG_WARNING     # Warp's messages would go to stdout
    _init_warp()
    share_precompiled_header()
    if opts.g and wp.is_cuda_available():
        return wp.get_cuda_device()
    if opts.g and "-g" in opts.explicit:
        _warn(opts, "no CUDA device: rendering on the CPU")
    return wp.get_device("cpu")


def _more_devices(opts, device) -> list:
    """The devices beside ``device`` that share the picture: -n N takes the first N visible CUDA devices
    (rtpict's process count; 1 by default); RPICT_GPU_DEVICES, a comma-separated list of Warp devices
    ("cuda:0,cuda:1", or "cpu,cpu" to split a picture on the CPU for tests), names them all."""
    import warp as wp
    names = [d.strip() for d in os.environ.get("RPICT_GPU_DEVICES", "").split(",") if d.strip()]
    if names:
        return [wp.get_device(n) for n in names[1:]]
    n = int(getattr(opts, "n", 1) or 1)
    if n <= 1 or not device.is_cuda:
        return []
    cuda = wp.get_cuda_devices()
    if n > len(cuda):
        _warn(opts, f"-n {n}: only {len(cuda)} CUDA devices visible")
    return [d for d in cuda if d != device][: max(0, n - 1)]


def _cpu_processes(opts, device) -> int:
    """-n N on the CPU: the processes among which each level's records and the picture's rows are split
    (rpict_gpu.forked), as rtpict's rtrace processes; 1 on a CUDA device or where RPICT_GPU_DEVICES names them."""
    n = int(getattr(opts, "n", 1) or 1)
    if n <= 1 or device.is_cuda or os.environ.get("RPICT_GPU_DEVICES", "").strip():
        return 1
    from .forked import can_fork
    if not can_fork():
        _warn(opts, f"-n {n}: no fork on this system: the picture is rendered by one process")
        return 1
    return n


def header_lines(octree_header: list[str], argv_words: list[str], view, pixaspect: float,
                 xyz: bool, frame: int = 0, prims=None) -> list[str]:
    """The header rpict writes (rpmain.c, rpict.c), octree lines first; FRAME= for a frame of -S; ``prims``: -pc's
    primaries (rpict's scolor_out keeps a 3-sample RGB as it is for them: only the header says so)."""
    lines = [h.rstrip("\n") for h in octree_header if not h.startswith("FORMAT=")]
    if not lines or not lines[0].startswith("#?"):
        lines.insert(0, "#?RADIANCE")
    lines.append(printargs(argv_words, PROGNAME))
    import warp as wp
    lines.append(f"SOFTWARE= rpict-gpu {__version__} (RADIANCE {RADIANCE_VERSION} semantics, "
                 f"Warp {wp.__version__})")
    if frame:
        lines.append(f"FRAME={frame}")
    lines.append(view_string(view))
    if pixaspect < 0.995 or pixaspect > 1.005:
        lines.append(f"PIXASPECT={pixaspect:f}")
    now = time.time()
    lines.append("CAPDATE= " + time.strftime("%Y:%m:%d %H:%M:%S", time.localtime(now)))
    lines.append("GMT= " + time.strftime("%Y:%m:%d %H:%M:%S", time.gmtime(now)))
    if not xyz:                                 # fputprims: -pc's primaries, else the standard ones
        lines.append("PRIMARIES= " + " ".join(f"{c:.4f}" for c in (prims or STDPRIMS)))
    return lines


def _progress_bar():
    """A progress bar on stderr when it is a terminal (and no -t)."""
    def bar(done: int, total: int, rays: int = 0) -> None:
        n = 40 * done // total
        sys.stderr.write(f"\r{PROGNAME}: [{'#' * n}{' ' * (40 - n)}] {100.0 * done / total:5.1f}%")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()
    return bar


class _Report:
    """-t N: rpict's report line ("N rays, P% after ...") at most every N seconds as rows finish, with the
    rays traced so far; and a line as each stage of the irradiance cache's build ends, which is most of an
    ambient run's time, when N seconds have passed since the last line."""

    def __init__(self, every: float, t0: float):
        self.every, self.t0, self.last = every, t0, t0

    def _times(self, now: float) -> str:
        return (f"after {time.process_time() / 3600:.3f}u 0.000s {(now - self.t0) / 3600:.3f}r hours on "
                f"{os.uname().nodename} (PID {os.getpid()})")

    def __call__(self, done: int, total: int, rays: int = 0) -> None:
        now = time.time()
        if now - self.last >= self.every or done == total:
            self.last = now
            sys.stderr.write(f"{PROGNAME}: {rays} rays, {100.0 * done / total:4.2f}% {self._times(now)}\n")

    def stage(self, name: str, rays: int) -> None:
        now = time.time()
        if now - self.last >= self.every:
            self.last = now
            sys.stderr.write(f"{PROGNAME}: irradiance cache, {name} done: {rays} rays {self._times(now)}\n")


def _progress_printer(opts, t0: float):
    """-t N: a _Report; else a progress bar where stderr is a terminal."""
    if opts.t <= 0:
        return _progress_bar() if sys.stderr.isatty() else None
    return _Report(opts.t, t0)


def run(argv: list[str]) -> int:
    try:
        opts, view, octree = parse_args(argv)
    except UsageError as e:
        return _fatal(str(e), e.severity)
    except RadError as e:
        return _fatal(str(e), e.severity)
    if opts.action == "defaults":
        print_defaults(opts, view, sys.stdout)
        return 0
    if opts.action == "version":
        print(f"{PROGNAME} {__version__}, following RADIANCE {RADIANCE_VERSION}'s rpict")
        return 0
    if opts.action == "features":
        print("rpict-gpu: GPU rendering with NVIDIA Warp")
        return 0
    if opts.e and "-e" in opts.explicit:
        try:
            sys.stderr = open(opts.e, "a")
        except OSError as err:
            return _fatal(f'cannot open error file "{opts.e}": {err.strerror}', "system")
    rgb = {"-cs"} if opts.cs == 3 else set()    # -cs 3: the three samples of RGB, which is what we render
    warn_unhonoured(opts, HONOURED | EVERY_PIXEL | PRETEST | rgb, progname=PROGNAME)
    if opts.explicit & EVERY_PIXEL and opts.ps > 1:     # (rpict's -ps 1 computes every pixel too, -pt unused)
        _warn(opts, f"-ps {opts.ps}: every pixel is computed (-ps and -pt have no effect)")
    recover = None
    restart = 0                                 # -S with -r N: the frame to restart from (rpict())
    if opts.r is not None and opts.S > 0 and opts.r.strip().lstrip("+-").isdigit():
        restart = int(opts.r)
        if restart < opts.S:
            return _fatal("recover frame less than start frame")
        if opts.o is None:
            return _fatal("missing output file specification")
    elif opts.r is not None and opts.S <= 0:
        recover = _recover_file(opts, opts.r, opts.o)
        if isinstance(recover, int):
            return recover
    if opts.o is not None and opts.S <= 0 and os.path.exists(opts.o):
        return _fatal(f'cannot open output file "{opts.o}": File exists', "system")
    unwritable = _unwritable_outputs(opts)        # checked before the work, as rpict opens them first
    if unwritable:
        return _fatal(unwritable, "system")
    t0 = time.time()
    try:
        from radparse.octree import read_octree
        oct_ = read_octree(octree, load_tree=False)
        # the picture size: normaspect, as rpict's main (-r: the recover file's view and size, as rpict())
        pa0, x0, y0 = opts.pa, opts.x, opts.y
        if recover is not None:
            size = _recovered_view(opts, recover, view)
            if size is not None:
                pa0, x0, y0 = 0.0, *size
        pa, xres, yres = normaspect(viewaspect(view), pa0, x0, y0)
        if xres <= 0 or yres <= 0:
            return _fatal("illegal picture resolution")
        device = _choose_device(opts)
        if os.environ.get("RPICT_GPU_DEVICES", "").strip():
            import warp as wp
            device = wp.get_device(os.environ["RPICT_GPU_DEVICES"].split(",")[0].strip())
        others = _more_devices(opts, device)
        processes = _cpu_processes(opts, device)
        from .camera import view_to_gpu
        from .compile import compile_scene
        from .render import OptsGPU, make_kernel, render, render_features
        t_read = time.time()
        compiled = compile_scene(oct_.scene, device, float(oct_.cusize), dr=int(opts.dr))
        others = [(compile_scene(oct_.scene, d, float(oct_.cusize), dr=int(opts.dr)), d) for d in others]
        ambfile = None
        if opts.af and opts.ab > 0 and opts.aa <= 0:
            _warn(opts, f'zero ambient accuracy so "{opts.af}" not opened')      # setambient
        if opts.af and opts.ab > 0 and opts.aa > 0 and opts.ad > 0:
            from .ambient.ambfile import read_records
            amb_notes: list[str] = []
            recs = read_records(opts.af, amb_notes) if os.path.exists(opts.af) else None
            for text in amb_notes:
                _warn(opts, text)
            amb_notes.clear()
            if not _ambfile_writable(opts.af):   # setambient: loaded from a read-only file, nothing written
                _warn(opts, f'loaded {0 if recs is None else len(recs["val"])} values from read-only ambient '
                            f'file "{opts.af}"')
                amb_notes = None
            if recs is not None:                 # positions in the device frame
                recs["pos"] = (recs["pos"] - compiled.origin).astype(np.float32)
            line = (f"{PROGNAME} -av {opts.av[0]:g} {opts.av[1]:g} {opts.av[2]:g} -aw {opts.aw} -ab {opts.ab} "
                    f"-aa {opts.aa:g} -ad {opts.ad} -as {opts.as_} -ar {opts.ar} -dr {opts.dr} -ds {opts.ds:g} "
                    f"-dt {opts.dt:g} -dc {opts.dc:g} -ss {opts.ss:g} -st {opts.st:g} -lr {opts.lr} -lw {opts.lw:g} "
                    f"-cw 380 780 -cs 3 {octree or ''}".rstrip())
            ambfile = (opts.af, recs, line, amb_notes)
    except RadError as e:
        return _fatal(str(e), e.severity)
    except OSError as e:
        return _fatal(f'cannot open ambient file "{opts.af}": {e.strerror}', "system")
    import warp as wp
    t_scene = time.time()
    g = OptsGPU()
    g.ds, g.dj, g.dv, g.bv = float(opts.ds), float(opts.dj), int(opts.dv), int(opts.bv)
    g.st, g.ss, g.lr, g.lw = float(opts.st), float(opts.ss), int(opts.lr), float(opts.lw)
    g.av = wp.vec3(*map(float, opts.av))
    g.me = wp.vec3(*map(float, opts.me))
    g.ma = wp.vec3(*map(float, opts.ma))
    g.mg, g.ms = float(opts.mg), float(opts.ms)
    g.pj = float(opts.pj)
    g.irrad = int(opts.i)
    g.pd = float(opts.pd)
    g.ambounce, g.ambdiv, g.ambssamp = int(opts.ab), int(opts.ad), int(opts.as_)
    g.ambacc = float(opts.aa) if opts.aa > 0 else 0.0
    g.ambdiv_final = int(opts.ag) if (opts.aa > 0 and opts.ag != -1) else int(opts.ad)   # Accelerad -ag
    g.cusize = float(compiled.cube_size)
    g.ambsel = 0 if opts.ambincl < 0 else 1
    listed = set(opts.amblist)
    skip = [int((name in listed) != bool(opts.ambincl)) for name in compiled.modifier_names] if g.ambsel else []
    g.amb_skip = wp.array(np.array(skip + [0], dtype=np.int32), dtype=int, device=device)
    g.seed = int(time.time_ns() % 1000003) if opts.u else 0
    wp.load_module(make_kernel(render_features(compiled, g))[0].module, device=device)   # compile (or load cached)
    if opts.dv and compiled.sources is not None and len(compiled.sources.kind):
        from .render import make_source_ray_kernel
        wp.load_module(make_source_ray_kernel(compiled.features).module, device=device)
    t_kernel = time.time()
    if opts.z is not None and compiled.features & {"glass", "dielectric"}:
        _warn(opts, "-z behind glass and dielectric surfaces is the distance to the surface seen "
                    "through them, not rpict's virtual distance")
    srcs = compiled.sources
    if srcs is None or not (len(srcs.kind) or (opts.ab > 0 and srcs.glow_skies)):
        _warn(opts, "no light sources found")        # marksources (6.0a: a glow sky counts at -ab > 0)
    for text in compiled.notices:
        _warn(opts, text)
    if "-dp" in opts.explicit and "virtual_sources" in compiled.features:
        _warn(opts, f"-dp {opts.dp}: virtual sources are not pretested: every shadow ray to them is traced")
    if opts.ss > 1.5 and compiled.features & {"plastic", "metal", "trans", "plastic2", "metal2", "trans2"}:
        _warn(opts, f"-ss {opts.ss:g}: one sample per rough specular reflection or transmission, weighted to "
                    "rpict's expectation (rpict takes -ss times the ray weight of them): more noise")
    for name in sorted(compiled.unsupported):
        _warn(opts, f"{name} is not yet supported by rpict-gpu: treated as void or skipped")
    frames = 0
    sequence = _frames(opts, view)
    pending = opts.r if opts.S > 0 else None    # -S -r: the frame it recovers still to come
    while True:
        try:
            view, seq, lastview = next(sequence)
        except StopIteration:
            break
        except RadError as e:                    # a view line setview refuses
            return _fatal(str(e), e.severity)
        if restart and seq < restart:
            continue                            # rpict: the views before the restart frame skipped
        out_path = opts.o if (opts.o is None or seq == 0) else _frame_name(opts.o, seq)
        if pending is not None:                 # this frame recovers: from its own file (-r N) or the one named
            pending, recover = None, _recover_file(opts, out_path if restart else opts.r, out_path)
            if isinstance(recover, int):
                return recover
            size = _recovered_view(opts, recover, view) if recover is not None else None
            pa0, x0, y0 = (0.0, *size) if size is not None else (opts.pa, opts.x, opts.y)
        pa, xres, yres = normaspect(viewaspect(view), pa0, x0, y0) if (seq == 0 or recover is not None) else \
            normaspect(viewaspect(view), opts.pa, opts.x, opts.y)
        if seq and out_path is not None and os.path.exists(out_path):
            if out_path == opts.o:                   # rpict: no %d in the name: every frame the same file
                return _fatal(f'cannot open output file "{out_path}"', "system")
            continue                                 # rpict: an existing frame is not clobbered
        if xres <= 0 or yres <= 0:
            _warn(opts, "empty output picture")
            continue
        code, records = _frame(opts, oct_, compiled, others, device, g, view, seq, pa, xres, yres, out_path,
                               ambfile, t0, t_read, t_scene, t_kernel, lastview, recover, processes)
        recover = None
        if code:
            return code
        frames += 1
        if records is not None:     # one cache for the sequence: the next frame starts from this one's records
            ambfile = (None, records, "", None) if ambfile is None else (ambfile[0], records, *ambfile[2:])
    if restart and pending is not None:
        return _fatal("unexpected EOF on view input")
    if frames == 0:
        _warn(opts, "no output produced")
    return 0


def _material_warnings(opts, compiled_scenes) -> None:
    """What the kernels flagged (SceneGPU.mat_warned), as rpict's objerror warnings, once per material for
    the run (rpict repeats them at every hit): aniso.c getacoords' and ashikhmin.c getacoords_as' fallback
    where the orientation vector lies along the normal; m_direct.c redirect's where a prism's direction is
    not finite or zero."""
    from .compile import MAT_ASHIK2, MAT_BSDF, PRISMS
    first = compiled_scenes[0]
    done = first.__dict__.setdefault("_warned_rows", set())      # (the same rows on every device)
    flagged = set()
    for c in compiled_scenes:
        flagged.update(int(r) for r in np.flatnonzero(c.gpu.mat_warned.numpy()[: len(c.material_names)]))
    for row in sorted(flagged - done):
        done.add(row)
        if first.material_kinds[row] in PRISMS:
            _warn(opts, f"compute error for {first.material_names[row]}")              # objerror
            continue
        if first.material_kinds[row] == MAT_BSDF:
            _warn(opts, f"Illegal orientation vector for {first.material_names[row]}")  # m_bsdf's objerror
            continue
        what = "bad" if first.material_kinds[row] == MAT_ASHIK2 else "illegal"
        _warn(opts, f"{what} orientation vector for {first.material_names[row]}")    # objerror


def _frame_name(pattern: str, seq: int) -> str:
    """rpict's sprintf(pout, seq): the frame's file name."""
    try:
        return pattern % seq
    except (TypeError, ValueError):
        return pattern


def _frames(opts, view):
    """The views to render, each with the view before it (for -pm) or None: the command line's, or with -S each
    view read from the standard input (rpict's nextview: every line that is a view changes the previous view),
    numbered from -S's value; as rpict's lastview, the first frame's previous view is the command line's where
    -S starts above 1, and none at 1."""
    if opts.S <= 0:
        yield view, 0, None
        return
    import copy
    from radparse.view import isview, setview, sscanview
    seq = int(opts.S)
    last = copy.deepcopy(view) if seq > 1 else None
    for line in sys.stdin:
        if not (isview(line) and sscanview(view, line) > 0):
            continue
        setview(view)                           # (RadError: the caller stops there)
        this = copy.deepcopy(view)
        yield this, seq, last
        last = this
        seq += 1


_RENAMED: dict = {}                             # -ro's renamed recover files: their names before


def _recover_file(opts, prvr: str, out: str | None):
    """-r/-ro: the file to recover from (rpict()): where it is also the output file ``out``, renamed first to a
    name of rpict's RFTEMPLATE beside it; None where that file is not there ("new output file"); an exit code
    for a rename that failed."""
    import tempfile
    if out is None or out != prvr:
        return prvr
    folder = os.path.dirname(prvr) or "."
    fd, tmp = tempfile.mkstemp(prefix="rf", dir=folder)
    os.close(fd)
    try:
        os.replace(prvr, tmp)
    except FileNotFoundError:
        os.unlink(tmp)
        _warn(opts, f'new output file "{prvr}"')
        return None
    except OSError as err:
        os.unlink(tmp)
        return _fatal(f'cannot rename "{prvr}" to "{tmp}": {err.strerror}', "system")
    _RENAMED[tmp] = prvr
    return tmp


def _recovered_view(opts, prvr: str, view):
    """rpict()'s viewfile of the recover file: its header's view lines applied to the view, and its size
    (width, height), or None with rpict's warning where there is none."""
    from radparse.view import viewfile

    from .picture import picture_size
    try:
        ok = viewfile(prvr, view)
        size = picture_size(prvr) if ok > 0 else None
    except (RadError, OSError, ValueError):
        ok, size = 0, None
    if not ok or size is None:
        _warn(opts, f'cannot recover view parameters from "{prvr}"')
        return None
    return size


def _oiio(out_path: str | None) -> bool:
    """Whether -o names a picture OpenImageIO writes (.exr, .tif, .png) rather than a Radiance one."""
    from .picture import OIIO_FORMATS
    return out_path is not None and os.path.splitext(out_path)[1].lower() in OIIO_FORMATS


def _header(opts, oct_, view, pa, seq) -> list[str]:
    return header_lines(oct_.header, opts.args[:opts.noptargs], view, pa, opts.out_prims == "XYZ", frame=seq,
                        prims=opts.pc if opts.out_prims == "custom" else None)


def _picture_bytes(opts, oct_, view, pa, seq, pixels, height: int | None = None) -> bytes:
    """The Radiance picture of ``pixels`` (_output_values); with ``height``, the first rows of a picture that
    tall."""
    from .picture import write_picture
    import io
    buf = io.BytesIO()
    fmt = "32-bit_rle_xyze" if opts.out_prims == "XYZ" else "32-bit_rle_rgbe"
    write_picture(buf, _output_values(opts, pixels), _header(opts, oct_, view, pa, seq), fmt=fmt, height=height)
    return buf.getvalue()


def _output_values(opts, pixels):
    """The picture's values as written: RGB, or with -pXYZ CIE XYZ in luminous units (scolor_out's xyzprims,
    WHTEFFICACY = 179 lm/W)."""
    if opts.out_prims == "XYZ":
        return pixels @ (WHTEFFICACY * rgb2xyz_matrix()).T.astype(np.float32)
    return pixels


def _write_radiance(out_path: str | None, data: bytes) -> None:
    """The picture to -o's file, which must not exist (never clobbered), or to the standard output."""
    if out_path is None:
        sys.stdout.buffer.write(data)
        sys.stdout.buffer.flush()
        return
    fd = os.open(out_path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    with os.fdopen(fd, "wb") as f:
        f.write(data)


def _frame(opts, oct_, compiled, others, device, g, view, seq, pa, xres, yres, out_path, ambfile, t0, t_read,
           t_scene, t_kernel, lastview=None, recover=None, processes=1):
    """One picture (frame seq of -S, or 0): rendered, written to out_path (or the standard output), with its
    -z, -ao and -t reports; -pm blurs toward ``lastview``, the frame before (rpict's); ``recover`` (-r): the
    file a killed run left, whose complete scanlines are kept and not rendered again (rpict's salvage), and
    which is removed once the picture is written; ``processes``: -n N on the CPU.  Returns the exit code and the cache's records (device
    frame), or None."""
    from .camera import view_to_gpu
    from .render import render
    t_start = time.time()
    z_path = _frame_name(opts.z, seq) if (opts.z is not None and seq) else opts.z
    ao_path = _frame_name(opts.ao, seq) if (opts.ao is not None and seq) else opts.ao
    if seq and opts.t > 0:                      # rpict.c rpict(): each frame's view, with -t
        sys.stderr.write(f"FRAME {seq}:{fprintview(view)}\n")
    report = _progress_printer(opts, t0)
    salvaged = None
    if recover is not None:                     # rpict's salvage
        from .picture import salvage_scanlines
        try:
            salvaged = salvage_scanlines(recover, xres, yres)
        except FileNotFoundError:
            _warn(opts, f'cannot open recover file "{recover}"')
        except ValueError:
            if recover in _RENAMED:             # (-ro: its data back under its own name, not left in the rf file)
                os.replace(recover, _RENAMED[recover])
                recover = _RENAMED.pop(recover)
            return _fatal(f'resolution mismatch in recover file "{recover}"'), None
        except OSError:
            _warn(opts, f'cannot open recover file "{recover}"')
        else:
            if salvaged is None:
                _warn(opts, f'bad recover file "{recover}" - not removed')
    first_row = 0 if salvaged is None else len(salvaged)
    view_gpu = view_to_gpu(view, compiled.origin)
    blur = opts.pm > 1e-6 and lastview is not None
    g.pm = float(opts.pm) if blur else 0.0
    try:
        result = render(compiled, view_gpu, g, xres, yres, device,
                        progress=report, cache_opts=opts, view=view,
                        ambfile=ambfile, others=others, keep_records=opts.S > 0, first_row=first_row,
                        lastview=view_to_gpu(lastview, compiled.origin) if blur else None, processes=processes)
    except KeyboardInterrupt as e:             # a signal: the finished scanlines are written, as rpict leaves them
        rows = getattr(e, "finished", None)
        if rows is not None and not _oiio(out_path):
            if first_row:
                rows[:first_row] = salvaged
            _write_radiance(out_path, _picture_bytes(opts, oct_, view, pa, seq, rows, yres))
        raise
    pixels = result.pixels
    for c in [compiled, *(c for c, _ in others)]:
        cut = c.recursion_error()
        if cut is not None:
            return _fatal(cut), None
    for text in (ambfile[3] or []) if ambfile else []:
        _warn(opts, text)
    _material_warnings(opts, [compiled, *(c for c, _ in others)])
    if opts.dv and opts.pd <= 1e-6 and not blur and compiled.sources is not None and len(compiled.sources.kind):
        from .render import make_source_ray_kernel
        from .srcdraw import draw_sources
        draw_sources(pixels, None, compiled, view, view_gpu, max(1, min(16, opts.ps)), device,
                     make_source_ray_kernel(compiled.features), bool(opts.bv), medium=(opts.me, opts.ma))
    if first_row:
        pixels[:first_row] = salvaged           # (as they were: their sources drawn by the run that made them)
    t_render = time.time()
    from .picture import write_picture
    import io
    header = _header(opts, oct_, view, pa, seq)
    data = _picture_bytes(opts, oct_, view, pa, seq, pixels)
    if z_path is not None:
        try:
            depth = np.ascontiguousarray(result.depth, dtype=np.float32)
            if first_row and os.path.exists(z_path):    # rpict: the z-file's salvaged scanlines kept
                old = np.fromfile(z_path, dtype=np.float32, count=first_row * xres)
                depth.reshape(-1)[:old.size] = old
            with open(z_path, "wb") as zf:
                zf.write(depth.tobytes())
        except OSError as err:
            return _fatal(f'cannot open z-file "{z_path}": {err.strerror}', "system"), None
    if _oiio(out_path):
        from .picture import write_oiio
        try:
            write_oiio(out_path, _output_values(opts, pixels), header, view_string(view))
        except OSError as err:
            return _fatal(f'cannot write output file "{out_path}": {err.strerror or err}', "system"), None
    else:
        try:
            _write_radiance(out_path, data)
        except OSError as err:
            return _fatal(f'cannot open output file "{out_path}": {err.strerror}', "system"), None
    if salvaged is not None:                    # rpict's salvage removes the file it recovered
        try:
            os.unlink(recover)
        except OSError:
            pass
    if ao_path is not None and result.cache_stats is not None:
        # -ao: where the first bounce found no record (the final gather's infill), as a picture
        if os.path.exists(ao_path):
            _warn(opts, f'coverage picture "{ao_path}" exists: not written')
        else:
            cov = io.BytesIO()
            write_picture(cov, np.repeat(result.uncovered[..., None], 3, axis=2),
                          [*header, "rpict-gpu: pixels' hemispheres where no record covered (-ao)"])
            with open(ao_path, "wb") as f:
                f.write(cov.getvalue())
    if opts.t > 0:
        t_end = time.time()
        sys.stderr.write(f"{PROGNAME}: read {t_read - t0:.3f} s, scene {t_scene - t_read:.3f} s, "
                         f"kernels {t_kernel - t_scene:.3f} s, render {t_render - t_start:.3f} s, "
                         f"write {t_end - t_render:.3f} s; {result.rays} rays in {result.seconds:.3f} s "
                         f"({result.rays / max(result.seconds, 1e-9) / 1e6:.2f} M rays/s) on {device}\n")
        sys.stderr.write(f"{PROGNAME}: of the scene, BVH build {compiled.bvh_seconds:.3f} s; {_memory_peaks(device)}\n")
        if result.cache_stats is not None:
            for line in result.cache_stats.lines():
                sys.stderr.write(f"{PROGNAME}: {line}\n")
            infilled = int(np.count_nonzero(result.uncovered)) if result.uncovered is not None else 0
            sys.stderr.write(f"{PROGNAME}: final gather: {result.gathered} hemispheres where no record covers "
                             f"({100 * infilled / max(1, xres * yres):.1f}% of the pixels)\n")
        elif opts.ab > 0:
            sys.stderr.write(f"{PROGNAME}: {result.gathered} hemispheres sampled at the pixels (-aa 0)\n")
    return 0, result.records


def _memory_peaks(device) -> str:
    """Peak memory for -t: the device's memory pool high-water mark (CUDA) and the process's peak resident set."""
    import resource

    import warp as wp
    host = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0      # kB on Linux
    text = f"peak host memory {host:.0f} MiB"
    dev = wp.get_device(device)
    if dev.is_cuda and wp.is_mempool_enabled(dev):
        text += f", peak device memory {wp.get_mempool_used_mem_high(dev) / 2 ** 20:.0f} MiB (Warp's memory pool)"
    return text


class Interrupted(KeyboardInterrupt):
    """A signal that ends the run (SIGHUP, SIGTERM; SIGINT is Python's KeyboardInterrupt)."""

    def __init__(self, name: str):
        super().__init__(name)
        self.name = name


SIGNAL_NAMES = {"SIGHUP": "Hangup", "SIGINT": "Interrupt", "SIGTERM": "Terminate", "SIGXCPU": "CPU limit exceeded"}


def _catch_signals() -> None:
    """rpict's sigdie: these signals end the run with "signal - <name>" and exit status 3, the finished
    scanlines written (_frame)."""
    import signal

    def die(signum, frame):
        raise Interrupted(SIGNAL_NAMES[signal.Signals(signum).name])
    for name in SIGNAL_NAMES:
        if name != "SIGINT" and hasattr(signal, name):
            signal.signal(getattr(signal, name), die)


def main() -> None:
    """The command: run(), with what escapes it reported in one line as Radiance's error() does (rterror.h's
    ERRACT_INIT: "system - " exits 2, "internal - " 3, a signal "signal - " 3), no traceback
    (RPICT_GPU_TRACEBACK=1 shows it).  The picture is written once it is whole; a signal writes the scanlines
    finished by then, which -r and -ro recover, as a killed rpict's picture."""
    _catch_signals()
    try:
        code = run(sys.argv[1:])
    except KeyboardInterrupt as e:
        code = _fatal(e.name if isinstance(e, Interrupted) else "Interrupt", "signal")
    except BrokenPipeError:                     # rpict's SIGPIPE
        try:
            sys.stdout = open(os.devnull, "w")  # (nothing more is flushed to the closed pipe)
        except OSError:
            pass
        code = _fatal("Broken pipe", "signal")
    except Exception as e:                      # a bug of ours, or the machine's: one line, not a traceback
        if os.environ.get("RPICT_GPU_TRACEBACK", "").strip() not in ("", "0"):
            raise
        if isinstance(e, MemoryError):
            sys.stderr.write(f"{PROGNAME}: system - out of memory\n")
            code = 2
        else:
            text = " ".join(str(e).split()) or "no message"
            sys.stderr.write(f"{PROGNAME}: internal - {type(e).__name__}: {text} "
                             f"(RPICT_GPU_TRACEBACK=1 shows where)\n")
            code = 3
    sys.exit(code)

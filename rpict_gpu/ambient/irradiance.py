"""Building the irradiance cache before the picture, as Jones & Reinhart's
parallel irradiance cache (Accelerad's createAmbientRecords):

1. seeds: the first diffuse hits of the eye's rays (one per pixel, or per
   -al pixels, or with -az a sphere of directions of equal solid angle around
   the eye, for animations), followed through specular and transmitting
   surfaces;
2. record locations per level by k-means (-ac clusters, -an iterations, -at
   threshold, -ax position weight): level 0 from the seeds; deeper levels
   either reuse level 0's locations ("enclosed") or cluster the diffuse hits
   of hemisphere rays cast from the level above ("open": what the eye does
   not see still gets records).  Enclosed only where the eye's view frames
   at least 95% of the first bounce's hits: a lookup no record covers gets
   -av, so records must be where the bounces land;
3. records computed from the deepest level (-ab - 1) up to 0, all of a
   level at once, each from its hemisphere's samples (ambcomp.c doambient,
   weight AVGREFL^level), whose diffuse hits read the level below through
   the cache; after each level its records join the Bvh.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

import numpy as np
import warp as wp

from ..raytree import AMB_LOOKUP, AMB_SEEDS
from .cache import RecordStore, ambient_radii, beyond_reach_kernel, covered_kernel
from .hemisphere import AVGREFL, MINADIV, RAMBIENT, Hemispheres, Overflow, new_queue
from .kmeans import kmeans
from .records import make_records

MAX_CANDIDATES_PER_CLUSTER = 64
REFINE_PASSES = 8           # -au refinement passes per level at the most
REFINE_MIN_PASS = 4096      # records a first refinement pass may add: 8 x -ac, at least this many (doubling)
STALLED = 0.97              # a pass that leaves more than this of the uncovered points uncovered ends -au's passes
COVERAGE_SAMPLE = 65536     # twice the most lookup points per level on which -au measures coverage
PLACEMENT_POOL = 1 << 20    # lookup points per level among which -au places records, a pool at a time
PLACEMENT_POOLS = 3         # pools per level at the most: the next is drawn where one is used up
KMEANS_POINTS = 65536       # points a refinement pass clusters at the most (k-means is points x clusters)
IN_VIEW = 0.95              # "enclosed" placement where the eye sees this much of what the bounces see
# A deeper level's record pays for itself where it spares at least this many of the level above's lookups a
# miss (the nearest record's search): a record with its hemisphere cost 115 us on the H100, a miss 0.36 us
# (docs/benchmarks.md, "What a miss costs"); 0 refines the deeper levels to -au whatever they cost
MISSES_PER_RECORD = float(os.environ.get("RPICT_GPU_MISSES_PER_RECORD", "320"))
# -au for the levels below the first bounce, for an A/B on a card (bench/ab_env.sh RPICT_GPU_DEEP_AU): their
# refinement costs time and, on the CPU evidence, buys no accuracy (docs/benchmarks.md); unset: -au itself
DEEP_AU = float(os.environ["RPICT_GPU_DEEP_AU"]) if os.environ.get("RPICT_GPU_DEEP_AU") else None


@dataclass
class CacheStats:
    levels: int = 0
    placement: str = "enclosed"          # (one level: no choice made)
    seeds: list = field(default_factory=list)          # candidate points per level
    locations: list = field(default_factory=list)      # record locations per level
    records: list = field(default_factory=list)        # records stored per level
    kmeans_iterations: list = field(default_factory=list)
    escape_fraction: float = 0.0
    in_view: float = 0.0
    loaded: int = 0                                     # records read from the ambient file
    loaded_uncovered: float = 0.0                       # the fraction of seeds they leave uncovered
    loaded_from: str = "the ambient file"               # (or, with -S, the frames before)
    uncovered: list = field(default_factory=list)      # per level (deepest first): fraction per refinement pass
    refine_stops: list = field(default_factory=list)   # per level (deepest first): why its refinement stopped
    beyond_reach: list = field(default_factory=list)   # per level (deepest first): measured points left to -av
    lookups: dict = field(default_factory=dict)         # level: (made, uncovered, given -av) by its records' use
    device_records: list = field(default_factory=list)  # records made on each device (-n N: several)
    made_by_processes: bool = False                     # (-n N on the CPU: by each process)
    seconds: dict = field(default_factory=dict)
    on_stage: object = None                             # called with (stage, rays so far) as each stage ends

    def ended(self, stage: str, seconds: float, counter=None) -> None:
        """A stage of the build took ``seconds``; ``on_stage`` (-t's report) hears of it."""
        self.seconds[stage] = seconds
        if self.on_stage is not None and counter is not None:
            self.on_stage(stage, int(counter.numpy()[0]))

    def lines(self) -> list[str]:
        out = [f"irradiance cache: {self.levels} levels"]
        if self.loaded:
            out[0] += (f", {self.loaded} records from {self.loaded_from} (leaving {100 * self.loaded_uncovered:.2f}% "
                       "of the seeds uncovered)")
        if self.levels > 1:
            out[0] += (f", {self.placement} placement (of the first bounce's hits {100 * self.in_view:.0f}% in "
                       f"view, {100 * self.escape_fraction:.0f}% leave the scene)")
        for lv in range(self.levels):
            out.append(f"  level {lv}: {self.seeds[lv]} candidates, {self.locations[lv]} locations "
                       f"({self.kmeans_iterations[lv]} k-means iterations), {self.records[lv]} records")
        reach = self.beyond_reach or [None] * len(self.uncovered)
        for lv, fr, why, far in zip(range(self.levels - 1, -1, -1), self.uncovered, self.refine_stops, reach):
            if fr:
                out.append(f"  level {lv} uncovered: " + " -> ".join(f"{100 * f:.2f}%" for f in fr)
                           + f" ({len(fr) - 1} refinement passes" + (f"; {why}" if why else "") + ")"
                           + (f"; {100 * far:.2f}% beyond every record's reach (-av)" if far is not None else ""))
        for lv in sorted(self.lookups):
            made, unc, lost = self.lookups[lv]
            if made:
                out.append(f"  level {lv} lookups by level {lv - 1}'s records: {made}, {100 * unc / made:.2f}% "
                           f"uncovered (the nearest record's value), {100 * lost / made:.2f}% beyond reach (-av)")
        if len(self.device_records) > 1:
            where = "by {} processes" if self.made_by_processes else "on {} devices"
            out.append(f"  records made {where.format(len(self.device_records))}: "
                       + ", ".join(map(str, self.device_records)))
        out.append("  " + ", ".join(f"{k} {v:.3f} s" for k, v in self.seconds.items()))
        return out


class RecordMaker:
    """Hemispheres.run's record mode: doambient's records for one level."""

    def __init__(self, store: RecordStore, level: int, minarad: float, maxarad: float, device):
        self.store = store
        self.level = level
        self.minarad = minarad
        self.maxarad = maxarad
        self.count = wp.array([store.count], dtype=int, device=device)
        self.device = device

    def launch(self, q, a, nreq, offs, frame_seed, h):
        wp.launch(make_records, dim=nreq, inputs=[q, a, offs, frame_seed, h.val, h.okf, h.xval, h.xok, h.hitv, h.dinv,
                                                  self.minarad, self.maxarad, self.level, self.store.cache,
                                                  self.count, self.store.capacity], device=self.device)

    def stored(self) -> int:
        return min(int(self.count.numpy()[0]), self.store.capacity)


@dataclass
class Points:
    """Points where records are made or looked up: positions, the normals of the sides sampled, and the medium
    a record's rays would start in there (extinction, medium state: medium.py): that of the ray that found the
    point (a seed under water is in the water, one in mist knows its sources), as Radiance's records, made
    along rays, start in their parent's."""
    pos: np.ndarray
    nrm: np.ndarray
    cext: np.ndarray
    scat: np.ndarray

    def __len__(self) -> int:
        return len(self.pos)

    def take(self, idx) -> "Points":
        return Points(self.pos[idx], self.nrm[idx], self.cext[idx], self.scat[idx])

    @classmethod
    def from_queue(cls, q, n: int) -> "Points":
        """The hemisphere requests of queue q (seeds: the first diffuse hits, in the medium of their rays)."""
        return cls(q.pos.numpy()[:n], q.onrm.numpy()[:n], q.cext.numpy()[:n], q.scat.numpy()[:n])

    @classmethod
    def concat(cls, parts: list["Points"]) -> "Points":
        return cls(*(np.concatenate([getattr(p, name) for p in parts]) for name in ("pos", "nrm", "cext", "scat")))

    @classmethod
    def in_global_medium(cls, pos, nrm, opts) -> "Points":
        """Points given without rays: in the global medium of -me, outside any mist."""
        n = len(pos)
        me = np.asarray([float(x) for x in opts.me], np.float32)
        return cls(np.asarray(pos, np.float32), np.asarray(nrm, np.float32), np.tile(me, (n, 1)),
                   np.ones(n, np.int32))


def _fill_queue(q, pts: Points, ns, wt, level, device, pix=None):
    """Hemisphere requests at points ``pts`` (their normals, their media) for records of ``level`` (or seed
    rays), into queue q."""
    n = len(pts)
    pos, onrm = pts.pos, pts.nrm
    if n > q.capacity:
        raise Overflow
    def put(name, arr, dt):
        wp.copy(getattr(q, name), wp.array(np.ascontiguousarray(arr), dtype=dt, device=device), count=n)
    put("pos", pos, wp.vec3)
    put("onrm", onrm, wp.vec3)
    put("nrm", onrm, wp.vec3)
    put("ac", np.full((n, 3), AVGREFL, np.float32), wp.vec3)
    put("coef", np.ones((n, 3), np.float32), wp.vec3)
    put("rweight", np.full(n, wt, np.float32), float)
    put("wt", np.full(n, wt, np.float32), float)
    put("ns", np.full(n, ns, np.int32), int)
    put("rlvl", np.full(n, level, np.int32), int)
    put("adepth", np.full(n, level + 1 if pix is None else 0, np.int32), int)
    put("atyp", np.full(n, RAMBIENT, np.int32), int)
    put("pix", np.arange(n, dtype=np.int32) if pix is None else pix, int)
    put("parent", np.full(n, -1, np.int32), int)
    put("cext", pts.cext, wp.vec3)
    put("scat", pts.scat, int)
    q.count.assign(np.array([n], dtype=np.int32))


def _hemisphere_seeds(compiled, opts, ropts, store, above: Points, lv, hemis, kernels, counter, device):
    """The first diffuse hits of hemisphere rays (max(sqrt(ad 0.5^lv), 6)
    divisions, as Accelerad's ambientDivisions) from the locations
    ``above``: the candidates for level lv's records (Points), and how many rays were cast."""
    div = max(int(round(math.sqrt(ropts.ad * AVGREFL ** lv))), 6)
    nrays = len(above) * div * div
    cap = 2 * nrays + 64                # (a ray split by glass finds more than one hit: then more room)
    mode, ss = opts.ambmode, opts.ambssamp
    opts.ambmode, opts.ambssamp = AMB_SEEDS, 0
    dummy = wp.zeros(max(1, len(above)), dtype=wp.vec3, device=device)
    rays_before = int(counter.numpy()[0])
    try:
        while True:
            if hemis is None or hemis.capacity < cap:
                hemis = Hemispheres(kernels[1:], device, cap, 1 << 22)
            _fill_queue(hemis.queues[0], above, div, 1.0, 0, device, pix=np.arange(len(above), dtype=np.int32))
            try:
                hemis.run(compiled.gpu, opts, store.cache, dummy, counter, max_waves=0)
                break
            except Overflow:            # the hits did not fit: again, with room for all of them
                cap = 2 * int(hemis.queues[1].count.numpy()[0]) + 64
                counter.assign(np.array([rays_before], dtype=np.int64))
    finally:
        opts.ambmode, opts.ambssamp = mode, ss
    qs = hemis.queues[1]
    n = min(int(qs.count.numpy()[0]), qs.capacity)
    return hemis, Points.from_queue(qs, n), nrays


SHARE_SEED_STEP = 1000003                  # share k's random numbers: opts.seed + k x this


def _forked_shares(opts, counter, nparts: int, work) -> list:
    """``work(k)`` for each share k < nparts at once: share 0 in this process, the others in forked children
    (-n N on the CPU, rpict_gpu.forked), each with random numbers of its own (its copy of ``opts``); the rays
    the children traced are added to ``counter``.  The results in share order."""
    from ..forked import run_forked

    def task(k):
        def run():
            if k == 0:
                return work(0)
            rays0 = int(counter.numpy()[0])
            opts.seed = int(opts.seed) + SHARE_SEED_STEP * k        # (the child's own copy of the options)
            return work(k), int(counter.numpy()[0]) - rays0
        return run
    first, *theirs = run_forked([task(k) for k in range(nparts)])
    for _, rays in theirs:
        counter.assign(counter.numpy() + rays)
    return [first, *(out for out, _ in theirs)]


def _hemisphere_seeds_shared(compiled, opts, ropts, store, above: Points, lv, hemis, kernels, counter, device,
                             share=None):
    """_hemisphere_seeds, split among ``share``'s processes where it has several (-n N on the CPU): each
    casts the rays of its share of ``above``, with random numbers of its own; the candidates in their order."""
    nparts = 1 if share is None else share.processes
    if nparts == 1 or len(above) < 2 * nparts:
        return _hemisphere_seeds(compiled, opts, ropts, store, above, lv, hemis, kernels, counter, device)
    parts = np.array_split(np.arange(len(above)), nparts)

    def seeds(k):
        hemis_k, pts, nrays = _hemisphere_seeds(compiled, opts, ropts, store, above.take(parts[k]), lv,
                                                hemis if k == 0 else None, kernels, counter, device)
        return (hemis_k if k == 0 else None), pts, nrays      # (a child's queues stay there)
    shares = _forked_shares(opts, counter, nparts, seeds)
    return shares[0][0], Points.concat([pts for _, pts, _ in shares]), sum(nrays for _, _, nrays in shares)


def averaged_ambient(av, aw: int, vals: np.ndarray) -> np.ndarray:
    """ambient.c dumbamb with -aw: -av averaged (in logs) with the values of
    the records computed so far, aw times its own weight; -av itself where
    -aw is 0 or there are no records."""
    av = np.asarray(av, np.float64)
    b = vals.astype(np.float64) @ np.array([0.265074126, 0.670114631, 0.064811243]) if len(vals) else np.zeros(0)
    b = b[b > 1e-6]
    if aw <= 0 or len(b) == 0:
        return av
    avsum, navsum = float(np.log(b).sum()), len(b)
    log_absorp = math.log(1.0 - AVGREFL)
    lum = float(av @ np.array([0.265074126, 0.670114631, 0.064811243]))
    if lum > 1e-6:
        d = math.exp((math.log(lum) * aw + avsum + log_absorp * navsum) / (aw + navsum)) / lum
        return av * d
    return np.full(3, math.exp(avsum / navsum + log_absorp))


def record_divisions(ad: int, wt: float) -> int:
    """samp_hemi's divisions per axis for a record of weight wt (at least MINADIV with the cache)."""
    return max(MINADIV, int(math.sqrt(ad * wt) + 0.5))


class DeviceShare:
    """Further devices (-n N) among which each level's records are split: every device makes makeambient's
    records for its share of the level's locations, reading a copy of the records of the levels below, and the
    new records are gathered into the first device's store before the next level reads them.  The picture
    is then the same in distribution as one device's (each share draws its own random numbers).
    ``processes`` > 1 (-n N on the CPU): the shares are made at once by forked copies of this process
    (rpict_gpu.forked), each in its copy of the store, rather than on further devices."""

    def __init__(self, others, kernels, opts_on, processes: int = 1):
        self.others = list(others)          # (compiled scene, device) of each further device
        self.kernels = kernels
        self.opts_on = opts_on              # render._opts_on: the device options copied to a device
        self.processes = max(1, processes)
        self.hemis = [None] * len(self.others)
        self.made = [0] * (max(self.processes, 1 + len(self.others)))

    def parts(self) -> int:
        return max(self.processes, 1 + len(self.others))


def _make_into(compiled, opts, store, hemis, pts: Points, ns, wt, lv, minarad, maxarad, counter, device):
    """makeambient's records at ``pts`` appended to ``store`` (not yet rebuilt): how many."""
    n0 = store.count
    _fill_queue(hemis.queues[0], pts, ns, wt, lv, device)
    maker = RecordMaker(store, lv, minarad, maxarad, device)
    hemis.run(compiled.gpu, opts, store.cache, None, counter, max_waves=0, records=maker)
    return maker.stored() - n0


def _add_records(compiled, opts, store, hemis, pts: Points, ns, wt, lv, minarad, maxarad, counter, device,
                 share=None):
    """makeambient's records of level lv at points ``pts``, appended to ``store``, whose Bvh is rebuilt;
    split among ``share``'s devices or processes as well where there is one (the store grows to hold them)."""
    store.reserve(store.count + len(pts))
    nparts = 1 if share is None else share.parts()
    if nparts == 1 or len(pts) < 2 * nparts:
        made = _make_into(compiled, opts, store, hemis, pts, ns, wt, lv, minarad, maxarad, counter, device)
        store.rebuild(store.count + made)
        if share is not None:
            share.made[0] += made
        return
    parts = np.array_split(np.arange(len(pts)), nparts)
    n0 = store.count
    if share.processes > 1:
        def make(k):
            made = _make_into(compiled, opts, store, hemis, pts.take(parts[k]), ns, wt, lv, minarad, maxarad,
                              counter, device)
            if k == 0:
                return made
            return {name: arr[n0:] for name, arr in store.numpy(n0 + made).items()}, made
        made, *gathered = _forked_shares(opts, counter, nparts, make)        # (the children's rays counted)
    else:
        from .cache import copy_store
        gathered = []
        # the further devices' shares, each into a copy of the store (one after another: two threads
        # launching on Warp's CPU device at once crash it, and a CUDA device's launches return at once)
        for k, ((comp_k, dev_k), idx) in enumerate(zip(share.others, parts[1:])):
            store_k = copy_store(store, dev_k, capacity=n0 + len(idx))
            opts_k = share.opts_on(opts, dev_k)
            opts_k.seed = int(opts.seed) + SHARE_SEED_STEP * (k + 1)      # its own random numbers
            if share.hemis[k] is None or share.hemis[k].capacity < len(idx):
                share.hemis[k] = Hemispheres(share.kernels[1:], dev_k, max(len(idx), 64), 1 << 22)
            counter_k = wp.zeros(1, dtype=wp.int64, device=dev_k)
            made_k = _make_into(comp_k, opts_k, store_k, share.hemis[k], pts.take(idx), ns, wt, lv, minarad,
                                maxarad, counter_k, dev_k)
            gathered.append((store_k, made_k, counter_k))
        made = _make_into(compiled, opts, store, hemis, pts.take(parts[0]), ns, wt, lv, minarad, maxarad,
                          counter, device)
        for _, _, counter_k in gathered:
            counter.assign(counter.numpy() + int(counter_k.numpy()[0]))      # the rays traced there count too
        gathered = [({name: arr[n0:] for name, arr in store_k.numpy(n0 + made_k).items()}, made_k)
                    for store_k, made_k, _ in gathered]
    share.made[0] += made
    end = n0 + made
    for k, (new, made_k) in enumerate(gathered):
        take = min(made_k, store.capacity - end)
        if take > 0:
            for name, arr in new.items():
                dst = getattr(store.cache, name)
                wp.copy(dst, wp.array(arr[:take], dtype=dst.dtype, device=device), dest_offset=end, count=take)
        end += max(take, 0)
        share.made[k + 1] += max(take, 0)
    store.rebuild(end)


def _refine(compiled, opts, ropts, store, hemis, query, lv, wt, ns, before, k, alpha, minarad, maxarad, kernels,
            counter, device, share=None, au=None, lookups=0):
    """-au: test the level's lookup points ``query`` (measured, placement pools: _lookup_points) against the
    records, cluster the uncovered points of the placement pool into new locations and make records there,
    until at most -au of the measured points is uncovered (or REFINE_PASSES); where a pool is used up (all
    covered, or its records no longer cover measured points) the next pool takes its place.
    Returns the hemisphere sampler, the uncovered fraction before each pass and why refinement stopped
    (the measured points are other lookups than the placement points: where a record covers little more than
    its own placement point, at low resolution, measured points can stay uncovered when no placement point is).

    A deeper level (lv > 0, ``lookups`` its expected lookups, from the level above's records) is refined for
    two reasons.  A lookup beyond every record's reach takes -av and loses light: those are refined to -au,
    with records placed where the pool's points are beyond reach.  A lookup that is only uncovered takes its
    nearest record's value (nearly as good, docs/benchmarks.md): those are refined only while a new record,
    at the last pass's rate, spares at least MISSES_PER_RECORD of them its miss, that is while it costs less
    time than it saves.  (A small picture's level 0 makes few records, whose lookups below do not pay for
    records in every gap.)"""
    measured, pools = query
    qpos, qnrm = measured.pos, measured.nrm
    au, au_name = (float(ropts.au), "-au") if au is None else (au, "RPICT_GPU_DEEP_AU")
    pool = 0
    placing = pools[0] if pools else measured.take(np.zeros(0, np.int64))
    rweight = 1.0 if lv == 0 else wt
    uncovered = []
    per_record = None                   # measured points each new record covered in the last pass
    previous = 1.0                      # the uncovered (or, light_only, beyond reach) fraction the last pass met
    stop = ""
    for refine in range(REFINE_PASSES + 1):
        if len(qpos) == 0 or len(placing) == 0:
            break
        cov = _covered(store, qpos, qnrm, rweight, lv, device)
        uncovered.append(float(1.0 - cov.mean()))
        if refine > 0:
            per_record = max(0.0, uncovered[-2] - uncovered[-1]) * len(qpos) / max(1, made)
        if au >= 1.0:
            stop = f"{au_name} 1: no refinement"
            break
        if uncovered[-1] <= au:
            stop = f"at most {au_name} uncovered"
            break
        if per_record is None:          # the first pass: as many as the level's records cover each
            per_record = (1.0 - uncovered[-1]) * len(qpos) / max(1, store.count - before)
        # a deeper level's misses that only take the nearest record's value: refined while a record pays
        light_only, lost = _misses_not_worth_records(store, measured, lv, wt, per_record, lookups, device)
        if light_only and lost <= au:
            stop = f"a record would spare fewer than the {MISSES_PER_RECORD:.0f} lookups' misses it costs"
            break
        target = lost if light_only else uncovered[-1]   # what the pass is to bring down
        if refine > 0 and target > STALLED * previous:
            if pool + 1 == len(pools):
                stop = ("stalled: the last pass's records covered few of the "
                        + ("points beyond reach" if light_only else "uncovered points"))
                break
            pool += 1                   # the gaps are narrower than this pool's spacing: a pool of other points
            placing = pools[pool]
        previous = target
        if refine == REFINE_PASSES:
            stop = "pass budget spent"
            break
        # the pool's points to place among: those no record covers, or (light_only) those beyond reach
        test, placeable = (beyond_reach_kernel, 1) if light_only else (covered_kernel, 0)
        up = placing.take(_per_point(test, store, placing.pos, placing.nrm, rweight, lv, device) == placeable)
        while len(up) == 0 and pool + 1 < len(pools):   # this pool covered: the next
            pool += 1
            placing = pools[pool]
            up = placing.take(_per_point(test, store, placing.pos, placing.nrm, rweight, lv, device) == placeable)
        if len(up) == 0:
            stop = "every placement point " + ("within a record's reach" if light_only else "covered")
            break
        # enough new records to cover the uncovered points at the last pass's rate (records made where
        # the level's first ones did not reach are smaller: edges, small objects), at least 64, at most
        # refine_per_pass(-ac, pass) and one per uncovered placement point
        want = target * len(qpos) / max(per_record, 1e-3)
        kn = int(min(len(up), refine_per_pass(k, refine), max(64, math.ceil(want))))
        if 4 * kn >= len(up):
            # nearly a record per point: a random choice of them does as well as clustering
            up = _subset(up, kn, 300 + 31 * lv + refine)
        elif kn < len(up):
            # k-means among a random subset where there are many (its cost grows with the points)
            up = _subset(up, max(2 * kn, KMEANS_POINTS), 200 + 31 * lv + refine)
            cl = kmeans(wp.array(up.pos, dtype=wp.vec3, device=device), wp.array(up.nrm, dtype=wp.vec3, device=device),
                        len(up), kn, alpha, int(ropts.an), float(ropts.at), device)
            up = up.take(cl.chosen)
        if hemis is None or hemis.capacity < len(up):
            hemis = Hemispheres(kernels[1:], device, max(len(up), 64), 1 << 22)
        n0 = store.count
        _add_records(compiled, opts, store, hemis, up, ns, wt, lv, minarad, maxarad, counter, device, share)
        made = store.count - n0
        if made == 0:
            stop = "no record could be made where points are uncovered"
            break
    if pool > 0:
        stop += f" ({pool + 1} placement pools)"
    return hemis, uncovered, stop


def _misses_not_worth_records(store, measured: Points, lv: int, wt: float, per_record: float, lookups: float,
                              device) -> tuple[bool, float]:
    """Whether a deeper level's next records would cost more time than the misses they spare (MISSES_PER_RECORD
    a record, each covering ``per_record`` measured points, as the last pass's records did, or the level's
    first records before any pass), and if so the fraction of the measured points beyond every record's
    reach (they take -av): (False, 0) where records pay, at level 0, or with no estimate of the lookups."""
    if lv == 0 or MISSES_PER_RECORD <= 0 or lookups <= 0 or len(measured) == 0:
        return False, 0.0
    if per_record * lookups / len(measured) >= MISSES_PER_RECORD:
        return False, 0.0
    return True, float(_beyond_reach(store, measured, wt, lv, device) or 0.0)


def expected_lookups(locs: list, queries: list, ad: int, ss: int) -> list[float]:
    """Per level, at most how many lookups the level above's records will make there (0 at level 0, whose
    lookups are the pixels'): each of the level above's records makes its hemisphere's strata and -as
    super-samples, and a level has its k-means locations and at most one record a point of its placement
    pools, or, below level 0, as many more as would each spare MISSES_PER_RECORD of its lookups a miss (the
    refinement rule).  A bound, not a count: at 1024 x 768 level 0 makes about a tenth of the records it
    allows.  It leaves out level 1's lookups by the final gather's hemispheres."""
    out = [0.0]
    most = 0.0                          # the level above's records at the most
    for lv in range(len(locs)):
        placed = float(sum(len(p) for p in queries[lv][1]))
        if lv > 0:
            wt = AVGREFL ** (lv - 1)
            out.append(most * (record_divisions(ad, wt) ** 2 + int(ss * wt + 0.5)))
            if MISSES_PER_RECORD > 0:
                placed = min(placed, out[-1] / MISSES_PER_RECORD)
        most = len(locs[lv]) + placed
    return out


def refine_per_pass(k: int, refine: int = 0) -> int:
    """The records -au's pass ``refine`` (from 0) may add to a level: 8 x -ac, at least REFINE_MIN_PASS, and
    twice as many at each pass after the first (-ac must not bound the coverage: that is what -au is for)."""
    return max(8 * k, REFINE_MIN_PASS) << refine


def max_levels(ab: int, lr: int, lw: float) -> int:
    """The levels worth computing (Accelerad): -ab, at most |-lr| (an
    ambient ray is a reflection), and only while a level's samples keep a
    weight of at least -lw."""
    levels = ab
    if lr != 0:
        levels = min(levels, abs(lr))
    while levels > 0 and AVGREFL ** levels < lw:
        levels -= 1
    return levels


def _lookup_points(pts: Points, seed: int):
    """A level's lookup points for -au, split into disjoint random sets: up to COVERAGE_SAMPLE / 2 on
    which coverage is measured (half of a few thousand points, a quarter of more), and of the rest up to
    PLACEMENT_POOLS pools of PLACEMENT_POOL among which new records are placed, a pool at a time.  (Where
    every point of a pool is covered, the gaps left are narrower than its points' spacing, and the next
    pool's points lie in some of them: the deeper levels have millions of candidates.)
    Measured where they were placed, records would cover the sample and little else (a small -aa, or
    records of minarad at edges and small objects), and the measured coverage would say nothing of the
    pixels'; placed among a small half, the refinement would run out of places while the sample stays
    uncovered."""
    order = np.random.default_rng(seed).permutation(len(pts))
    n = len(pts)
    # half of a few points, a quarter of more (at least 4096: an estimate of 0.5% within 0.1%), 32768 at most
    nm = min(COVERAGE_SAMPLE // 2, max((n + 3) // 4, min((n + 1) // 2, 4096)))
    meas = np.sort(order[:nm])
    pools = [pts.take(np.sort(order[a:a + PLACEMENT_POOL]))
             for a in range(nm, min(n, nm + PLACEMENT_POOLS * PLACEMENT_POOL), PLACEMENT_POOL)]
    return pts.take(meas), pools


def _subset(pts: Points, n: int, seed: int) -> Points:
    """At most n of the points (a random subset)."""
    if len(pts) <= n:
        return pts
    pick = np.sort(np.random.default_rng(seed).choice(len(pts), n, replace=False))
    return pts.take(pick)


def _per_point(kernel, store: RecordStore, pos, nrm, rweight: float, level: int, device) -> np.ndarray:
    """``kernel`` (covered_kernel, beyond_reach_kernel) at each point: its 0 or 1 there."""
    out = wp.zeros(len(pos), dtype=int, device=device)
    wpos = wp.array(np.ascontiguousarray(pos), dtype=wp.vec3, device=device)
    wnrm = wp.array(np.ascontiguousarray(nrm), dtype=wp.vec3, device=device)
    wp.launch(kernel, dim=len(pos), inputs=[store.cache, wpos, wnrm, rweight, level, out], device=device)
    return out.numpy()


def _covered(store: RecordStore, pos, nrm, rweight: float, level: int, device) -> np.ndarray:
    """1 where a lookup at level ``level`` by a ray of weight ``rweight`` finds records."""
    return _per_point(covered_kernel, store, pos, nrm, rweight, level, device)


def _beyond_reach(store: RecordStore, pts: Points, rweight: float, level: int, device) -> float | None:
    """The fraction of ``pts`` where a lookup at ``level`` inside a record's hemisphere finds no record that
    covers it and none within reach to stand in, so that it takes -av (None without points): of a deeper
    level's uncovered lookups, the ones that lose light."""
    if len(pts) == 0 or store.count == 0:
        return None
    return float(_per_point(beyond_reach_kernel, store, pts.pos, pts.nrm, rweight, level, device).mean())


def _fraction_in_view(view, pts, sample: int = 2000) -> float:
    """The fraction of points ``pts`` inside the view's frame (occlusion
    not considered), from a sample of them (image.c viewloc)."""
    from radparse.view import VL_GOOD, viewloc
    if view is None or len(pts) == 0:
        return 0.0
    pick = pts[np.random.default_rng(1).choice(len(pts), min(sample, len(pts)), replace=False)]
    seen = 0
    for p in pick:
        ip, flags = viewloc(view, p)
        seen += int(flags == VL_GOOD and 0.0 <= ip[0] <= 1.0 and 0.0 <= ip[1] <= 1.0 and ip[2] > 0.0)
    return seen / len(pick)


def build_cache(compiled, view_gpu, opts, ropts, width: int, height: int, device, kernels, counter,
                view=None, preload=None, share=None, on_stage=None) -> tuple[RecordStore, CacheStats]:
    """The records of every level for this view (``opts`` the device options,
    ``ropts`` the command line's); ``share``, a DeviceShare, splits each level's records among devices;
    ``on_stage(stage, rays)`` hears as each stage ends (CacheStats.ended)."""
    stats = CacheStats(on_stage=on_stage)
    t0 = time.perf_counter()
    minarad, maxarad = ambient_radii(float(compiled.cube_size), int(ropts.ar))
    aa = float(ropts.aa)
    levels = max_levels(int(ropts.ab), int(ropts.lr), float(ropts.lw))
    stats.levels = levels
    k = int(ropts.ac)
    # (room for the first passes; refinement makes more where it needs it)
    store = RecordStore(max(1, levels * (2 * k + 4 * refine_per_pass(k)))
                        + (0 if preload is None else len(preload["val"])),
                        aa, minarad, device)
    if levels == 0:
        return store, stats
    store.cache.tallying = int(int(ropts.t) > 0)          # -t reports the deeper levels' lookups
    alpha = float(ropts.ax) / (aa * maxarad)                # Accelerad: the position's weight in k-means
    mode0, seed0, ss0 = opts.ambmode, opts.seed, opts.ambssamp
    # 1. seeds from the eye: the view's pixels (every -al), or -az's sphere of directions
    stride = max(1, int(ropts.al))
    sw, sh = max(1, -(-width // stride)), max(1, -(-height // stride))
    az = int(getattr(ropts, "az", 0))
    nprim = (az // 2) * az if az > 1 else sw * sh
    cap = 2 * nprim + 64
    out = wp.empty(sw * sh, dtype=wp.vec4, device=device)
    opts.ambmode = AMB_SEEDS
    for _ in range(6):
        q = new_queue(cap, device)
        if az > 1:
            wp.launch(kernels[0], dim=nprim, inputs=[compiled.gpu, view_gpu, view_gpu, opts, store.cache, q, sw, sh, 0,
                                                     out, counter, az], device=device)
        else:                                   # (the seeds not blurred by -pm: their view is their last)
            wp.launch(kernels[0], dim=sw * sh, inputs=[compiled.gpu, view_gpu, view_gpu, opts, store.cache, q, sw, sh,
                                                       0, out, counter, 0], device=device)
        nseeds = int(q.count.numpy()[0])
        if nseeds <= cap:
            break
        cap = 2 * nseeds
    stats.ended("seeds", time.perf_counter() - t0, counter)
    hemis = None
    pts = Points.from_queue(q, nseeds)          # the seeds, each in the medium of the ray that found it
    if preload is not None and len(preload["val"]):
        # records from an ambient file: used as they are, and the build below goes on only from the
        # seeds they leave uncovered, with -ac scaled down to those, each level making records only where
        # the file has none (a second view of a scene builds only what it adds)
        n = len(preload["val"])
        for name, arr in preload.items():
            getattr(store.cache, name).assign(np.concatenate([arr, np.zeros((store.capacity - n,) + arr.shape[1:],
                                                                            arr.dtype)]))
        store.rebuild(n)
        stats.loaded = n
        cov = _covered(store, pts.pos, pts.nrm, 1.0, 0, device) if len(pts) else np.zeros(0, int)
        stats.loaded_uncovered = float(1.0 - cov.mean()) if len(cov) else 0.0
        pts = pts.take(cov == 0)
        k = max(1, math.ceil(k * stats.loaded_uncovered))
        if stats.loaded_uncovered <= float(ropts.au) or len(pts) == 0:
            stats.records, stats.seeds, stats.locations, stats.kmeans_iterations = ([0] * levels for _ in range(4))
            stats.uncovered = [[] for _ in range(levels - 1)] + [[stats.loaded_uncovered]]
            stats.refine_stops = [""] * levels
            opts.ambmode, opts.seed, opts.ambssamp = mode0, seed0, ss0
            stats.ended("total", time.perf_counter() - t0, counter)
            return store, stats
    locs = []                   # per level: the record locations (Points)
    queries = []                # per level: points its lookups will be made at (the candidates), for -au
    for lv in range(levels):
        t1 = time.perf_counter()
        if lv > 1 and stats.placement == "enclosed":
            queries.append(queries[1])                  # the first bounce's hits stand for the deeper ones
        if lv > 0 and (lv == 1 or stats.placement == "open"):
            # 2. hemisphere rays from the level above: their first diffuse hits
            hemis, pts, nrays = _hemisphere_seeds_shared(compiled, opts, ropts, store, locs[lv - 1], lv, hemis,
                                                         kernels, counter, device, share)
            if lv == 1:
                stats.escape_fraction = max(0.0, 1.0 - len(pts) / max(1, nrays))
                stats.in_view = _fraction_in_view(view, pts.pos + compiled.origin)
                if stats.in_view < IN_VIEW:
                    stats.placement = "open"
        if len(queries) == lv:                          # the lookups' points: the candidates
            queries.append(_lookup_points(pts, 100 + lv))
        if lv > 0 and stats.placement == "enclosed":
            locs.append(locs[0])                        # the same locations at every level
            stats.seeds.append(len(locs[0]))
            stats.locations.append(len(locs[0]))
            stats.kmeans_iterations.append(0)
            continue
        stats.seeds.append(len(pts))
        if len(pts) == 0:
            locs.append(pts)
            stats.locations.append(0)
            stats.kmeans_iterations.append(0)
            continue
        if len(pts) > MAX_CANDIDATES_PER_CLUSTER * k:     # a random subset keeps k-means' cost bounded
            pick = np.sort(np.random.default_rng(lv).choice(len(pts), MAX_CANDIDATES_PER_CLUSTER * k, replace=False))
            pts = pts.take(pick)
        wpos = wp.array(np.ascontiguousarray(pts.pos), dtype=wp.vec3, device=device)
        wnrm = wp.array(np.ascontiguousarray(pts.nrm), dtype=wp.vec3, device=device)
        cl = kmeans(wpos, wnrm, len(pts), k, alpha, int(ropts.an), float(ropts.at), device)
        locs.append(pts.take(cl.chosen))
        stats.locations.append(len(cl.chosen))
        stats.kmeans_iterations.append(cl.iterations)
        stats.ended(f"locations {lv}", time.perf_counter() - t1, counter)
    # 3. records from the deepest level up
    opts.ambmode, opts.ambssamp = AMB_LOOKUP, ss0
    lookups = expected_lookups(locs, queries, int(ropts.ad), int(ropts.as_))
    stats.records = [0] * levels
    for lv in range(levels - 1, -1, -1):
        t1 = time.perf_counter()
        lpts = locs[lv]
        wt = AVGREFL ** lv
        if stats.loaded and len(lpts):          # only where the ambient file's records do not reach
            c = _covered(store, lpts.pos, lpts.nrm, 1.0 if lv == 0 else wt, lv, device)
            lpts = lpts.take(c == 0)
        ns = record_divisions(ropts.ad, wt)
        if len(lpts) and (hemis is None or hemis.capacity < max(len(lpts), k)):
            hemis = Hemispheres(kernels[1:], device, max(len(lpts), k, 64), 1 << 22)
        before = store.count
        tally0 = store.lookups()[lv + 1] if lv + 1 < levels and store.cache.tallying else None
        # -aw: the records so far average into -av.  Radiance averages the values made so far, in its
        # own order, so most of its records already see an averaged -av: the deepest level is made
        # twice here, the first time only to give the average
        passes = 2 if (int(ropts.aw) > 0 and lv == levels - 1) else 1
        for _ in range(passes if len(lpts) else 0):     # (none where the file covers every location)
            store.rebuild(before)
            _add_records(compiled, opts, store, hemis, lpts, ns, wt, lv, minarad, maxarad, counter, device, share)
            if int(ropts.aw) > 0:
                opts.av = wp.vec3(*averaged_ambient(ropts.av, int(ropts.aw), store.numpy()["val"]))
        # -au: records where the level's lookups would find none, until few are left uncovered
        hemis, uncovered, stop = _refine(compiled, opts, ropts, store, hemis, queries[lv], lv, wt, ns, before, k,
                                         alpha, minarad, maxarad, kernels, counter, device, share,
                                         DEEP_AU if lv > 0 else None, lookups[lv])
        stats.uncovered.append(uncovered)
        stats.refine_stops.append(stop)
        stats.beyond_reach.append(_beyond_reach(store, queries[lv][0], wt, lv, device)   # (-t reports it)
                                  if lv > 0 and store.cache.tallying else None)
        stats.records[lv] = store.count - before
        if tally0 is not None and share is None:    # (other devices' and processes' lookups are theirs)
            stats.lookups[lv + 1] = tuple(int(n) for n in store.lookups()[lv + 1] - tally0)
        stats.ended(f"records {lv}", time.perf_counter() - t1, counter)
    opts.ambmode, opts.seed, opts.ambssamp = mode0, seed0, ss0     # opts.av stays averaged (-aw)
    if share is not None:
        stats.device_records = list(share.made)
        stats.made_by_processes = share.processes > 1
    stats.ended("total", time.perf_counter() - t0, counter)
    return store, stats


def records_at(compiled, opts, ropts, pos, nrm, level: int, device, kernels) -> dict:
    """Records of ``level`` computed at the given points and (sampled-side)
    normals, as makeambient would make them there: for tests and tools.
    Returns their fields as numpy arrays (failed records left out)."""
    minarad, maxarad = ambient_radii(float(compiled.cube_size), int(ropts.ar))
    store = RecordStore(len(pos), float(ropts.aa), minarad, device)
    wt = AVGREFL ** level
    ns = record_divisions(ropts.ad, wt)
    hemis = Hemispheres(kernels[1:], device, max(len(pos), 64), 1 << 22)
    mode = opts.ambmode
    opts.ambmode = AMB_LOOKUP
    counter = wp.zeros(1, dtype=wp.int64, device=device)
    _add_records(compiled, opts, store, hemis, Points.in_global_medium(np.asarray(pos) - compiled.origin, nrm, opts),
                 ns, wt, level, minarad, maxarad, counter, device)
    opts.ambmode = mode
    out = store.numpy()
    out["pos"] = out["pos"] + compiled.origin        # world positions, as given
    return out

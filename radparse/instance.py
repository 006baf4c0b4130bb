"""Resolving a Scene's ``instance`` and ``mesh`` objects (``common/instance.c``,
``common/mesh.c``: getinstance, getscene, getmeshinst, getmesh).

Each such object names a file in ``sargs[0]`` and a transform in
``sargs[1:]``.  The file is found as ``getpath(name, getrlibpath(), R_OK)``
does: a name that is absolute or starts with ``.`` or ``~`` is used as it is;
any other (even one holding a ``/``) is tried in each directory of
``RAYPATH`` in turn (an empty entry is the current directory; the default is
:data:`DEFPATH`).  An instance's octree is read into a Scene of its own (its
object numbers start at 0; an unfrozen one re-reads its scene files relative
to the current directory, as readoct does); a mesh is read with
:func:`radparse.rtmesh.read_mesh`.  Files are cached by resolved path, so a
hundred instances of one octree read it once.

The world bounding box of each object is that of its octree's (or mesh's)
cube with its 8 corners transformed, as ``ot/bbox.c`` computes it for oconv
and getbbox.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from .errors import RadError, RadSystemError
from .octree import Octree, read_octree
from .otypes import OBJ_INSTANCE, OBJ_MESH
from .rtmesh import Mesh, read_mesh
from .scene import Scene
from .xform import Transform, parse_transform

#: Radiance's default library search path (``common/paths.h`` on Unix):
#: the current directory, then the library directory.
DEFPATH = ":/usr/local/lib/ray"
ULIBVAR = "RAYPATH"


def getrlibpath() -> str:
    """getrlibpath: $RAYPATH, or DEFPATH when it is not set."""
    v = os.environ.get(ULIBVAR)
    return DEFPATH if v is None else v


def _split_path(searchpath: str) -> list[str]:
    """The directories getpath's do-while loop visits: an empty entry is
    tried (as the current directory) except a trailing one."""
    parts = searchpath.split(os.pathsep)
    if len(parts) > 1 and parts[-1] == "":
        parts.pop()
    return parts


def getpath(fname: str, searchpath: str | None, mode: int = os.R_OK, cwd: str | None = None) -> str | None:
    """getpath (common/getpath.c): the path of ``fname``, or None.  With
    ``cwd``, relative paths are taken (and returned) relative to it."""
    if not fname:
        return fname

    def acc(p: str) -> bool:
        q = p if cwd is None or os.path.isabs(p) else os.path.join(cwd, p)
        return os.access(q, mode)

    def out(p: str) -> str:
        return p if cwd is None or os.path.isabs(p) else os.path.join(cwd, p)

    pname = ""
    if os.path.isabs(fname):
        pname = fname
    elif fname[0] == ".":
        pname = fname
    elif fname[0] == "~":
        rest = fname[1:]
        k = rest.find("/")
        user, tail = (rest, "") if k < 0 else (rest[:k], rest[k:])
        home = os.path.expanduser("~" + user)
        if home.startswith("~"):
            return None
        pname = home + tail
    if pname:
        return out(pname) if searchpath is None or acc(pname) else None
    if searchpath is None:
        return out(fname)
    for d in _split_path(searchpath):
        cand = d + ("" if not d or d.endswith("/") else "/") + fname
        if acc(cand):
            return out(cand)
    return None


@dataclass
class Instance:
    """A resolved ``instance`` or ``mesh`` object of a Scene."""

    index: int                          # the object in its Scene
    otype: int                          # OBJ_INSTANCE or OBJ_MESH
    file: str                           # sargs[0]
    path: str                           # where getpath found it
    xf: Transform                       # object -> world (fwd) and back (inv)
    octree: Octree | None = None        # an instance's octree (octree.scene: its objects)
    mesh: Mesh | None = None            # a mesh
    bbox_min: np.ndarray = field(default_factory=lambda: np.zeros(3))
    bbox_max: np.ndarray = field(default_factory=lambda: np.zeros(3))
    children: list["Instance"] = field(default_factory=list)   # instances inside an instance octree

    @property
    def is_mesh(self) -> bool:
        return self.otype == OBJ_MESH

    @property
    def scene(self) -> Scene | None:
        """The instance's own objects (an instance octree's), or the mesh's materials."""
        if self.octree is not None:
            return self.octree.scene
        return self.mesh.materials if self.mesh is not None else None


def cube_bbox(cuorg, cusize: float, xf: Transform) -> tuple[np.ndarray, np.ndarray]:
    """The 8 corners of a cube through ``xf``, boxed (bbox.c)."""
    corners = np.array([[cuorg[i] + (cusize if j & 1 << i else 0.0) for i in range(3)] for j in range(8)])
    w = xf.points(corners)
    return w.min(axis=0), w.max(axis=0)


class InstanceLoader:
    """Loads instance octrees and meshes once each (by resolved path)."""

    def __init__(self, searchpath: str | None = None, cwd: str | None = None, recursive: bool = True):
        self.searchpath = searchpath
        self.cwd = cwd
        self.recursive = recursive
        self.octrees: dict[str, Octree] = {}
        self.meshes: dict[str, Mesh] = {}
        self.nested: dict[str, list[Instance]] = {}
        self._busy: set[str] = set()

    def _find(self, name: str, what: str, where: str | None) -> str:
        sp = self.searchpath if self.searchpath is not None else getrlibpath()
        p = getpath(name, sp, os.R_OK, self.cwd)
        if p is None:
            raise RadSystemError(f'cannot find {what} file "{name}"', where)
        return p

    def octree(self, name: str, where: str | None = None) -> tuple[str, Octree]:
        path = self._find(name, "octree", where)
        key = os.path.abspath(path)
        oct = self.octrees.get(key)
        if oct is None:
            oct = read_octree(path, Scene(), load_scene=True, load_tree=True, cwd=self.cwd)
            self.octrees[key] = oct
        return key, oct

    def mesh(self, name: str, where: str | None = None) -> tuple[str, Mesh]:
        path = self._find(name, "mesh", where)
        key = os.path.abspath(path)
        m = self.meshes.get(key)
        if m is None:
            m = read_mesh(path)
            self.meshes[key] = m
        return key, m

    def resolve(self, scene: Scene) -> list[Instance]:
        """Every instance and mesh object of ``scene``, in object order."""
        ot = np.asarray(scene.otype)
        out = []
        for i in np.flatnonzero((ot == OBJ_INSTANCE) | (ot == OBJ_MESH)).tolist():
            out.append(self.resolve_one(scene, i))
        return out

    def resolve_one(self, scene: Scene, i: int) -> Instance:
        t = int(scene.otype[i])
        sargs = scene.sargs[i]
        where = scene.where(i)
        desc = scene.describe(i)
        if t not in (OBJ_INSTANCE, OBJ_MESH):
            raise RadError(f"{desc}: not an instance or mesh", where)
        if len(sargs) < 1:
            raise RadError(f"{desc}: bad # of arguments", where)
        xf = parse_transform(sargs[1:], where, desc)
        if t == OBJ_INSTANCE:
            key, oct = self.octree(sargs[0], where)
            inst = Instance(i, t, sargs[0], key, xf, octree=oct)
            lo, hi = cube_bbox(oct.cuorg, oct.cusize, xf)
            if self.recursive:
                inst.children = self._nested(key, oct, where)
        else:
            key, m = self.mesh(sargs[0], where)
            inst = Instance(i, t, sargs[0], key, xf, mesh=m)
            lo, hi = cube_bbox(m.cuorg, m.cusize, xf)
        inst.bbox_min, inst.bbox_max = lo, hi
        return inst

    def _nested(self, key: str, oct: Octree, where: str | None) -> list[Instance]:
        got = self.nested.get(key)
        if got is not None:
            return got
        if key in self._busy:
            raise RadError(f'instance octree "{key}" contains itself', where)
        self._busy.add(key)
        try:
            got = self.resolve(oct.scene)
        finally:
            self._busy.discard(key)
        self.nested[key] = got
        return got


def resolve_instances(scene: Scene, loader: InstanceLoader | None = None, cwd: str | None = None,
                      searchpath: str | None = None) -> list[Instance]:
    """Resolve every instance and mesh object of ``scene`` (see the module
    docstring).  Pass one ``loader`` to share its file cache between scenes."""
    if loader is None:
        loader = InstanceLoader(searchpath, cwd)
    return loader.resolve(scene)


def scene_bbox(scene: Scene, instances: list[Instance] | None = None, loader: InstanceLoader | None = None):
    """The bounding box of the instance and mesh objects of ``scene`` (a
    part of what getbbox prints; other surfaces are not counted here)."""
    if instances is None:
        instances = resolve_instances(scene, loader)
    if not instances:
        return None
    lo = np.min([x.bbox_min for x in instances], axis=0)
    hi = np.max([x.bbox_max for x in instances], axis=0)
    return lo, hi

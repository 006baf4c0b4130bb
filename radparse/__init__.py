"""radparse: Radiance's scene, octree, mesh and view files read exactly as
rpict reads them, into numpy arrays (pure Python and numpy, no Warp).

Modules, one concept each:

- :mod:`radparse.reader`    scene descriptions (readobj.c)
- :mod:`radparse.scene`     the objects, struct-of-arrays
- :mod:`radparse.otypes`    the 59 object types (otypes.h)
- :mod:`radparse.octree`    octree files, frozen and unfrozen (readoct.c)
- :mod:`radparse.rtmesh`    Radiance_tmesh files (readmesh.c)
- :mod:`radparse.xform`     transform arguments (xf.c)
- :mod:`radparse.instance`  instance and mesh objects placed in the world
- :mod:`radparse.geometry`  triangles, analytic primitives, the bounding cube
- :mod:`radparse.view`      views, view files, normaspect, viewray (image.c)
- :mod:`radparse.expandarg` ``@file`` and ``$VAR`` arguments (expandarg.c)
- :mod:`radparse.census`    ``python -m radparse census``
"""

from .errors import RadError
from .reader import read_scene
from .scene import Scene

__all__ = ["RadError", "Scene", "read_scene"]
RADIANCE_VERSION = "6.0a"

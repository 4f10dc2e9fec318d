"""modellib: a numpy labeled-mesh library for procedural modeling.

The four tools of "Procedural Modeling Facilities for Hierarchical Object
Generation": bounding-box selection, manifold extrusion, curve shaping and √2
subdivision, scripted through `Model`; and a skeleton and skin from the part
hierarchy (`rig`), as the paper's §3.1 keeps it for.
"""

from . import curves, export, recipes, rig
from ._version import __version__
from .errors import ProcModelError
from .model import Extrusion, Faces, Model
from .recipes import build
from .selection import Selection

__all__ = [
    "Extrusion",
    "Faces",
    "Model",
    "ProcModelError",
    "Selection",
    "__version__",
    "build",
    "curves",
    "export",
    "recipes",
    "rig",
]

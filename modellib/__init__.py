"""modellib: a numpy labeled-mesh library for procedural modeling.

The four tools of "Procedural Modeling Facilities for Hierarchical Object
Generation": bounding-box selection, manifold extrusion, curve shaping and √2
subdivision, scripted through `Model`.
"""

from . import curves, export, recipes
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
]

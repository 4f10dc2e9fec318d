"""The one exception hierarchy of modellib.

Every error the library raises on bad input is a `ProcModelError`. Errors about
values are also `ValueError`s and unknown names are also `KeyError`s, so callers
may catch either the library's type or the builtin one. Messages name the
parameter and the reason.
"""


class ProcModelError(Exception):
    """Base of every modellib error."""

    def __str__(self) -> str:  # KeyError would otherwise repr() the message
        return str(self.args[0]) if self.args else ""


class InvalidMeshError(ProcModelError, ValueError):
    """The mesh arrays are not a valid polygon mesh."""


class InvalidFaceError(InvalidMeshError):
    """A face has fewer than 3 distinct vertices or an index out of range."""


class NonManifoldError(InvalidMeshError):
    """An edge has more than two faces, or a vertex is a bowtie."""


class OrientationError(InvalidMeshError):
    """Neighbouring faces traverse their shared edge in the same direction."""


class SelectionError(ProcModelError):
    """A selection cannot be used here (another model's, or released)."""


class EmptySelectionError(SelectionError, ValueError):
    """An operation needs at least one face and the selection has none."""


class InvalidRatioError(SelectionError, ValueError):
    """A bounding-box ratio is NaN, outside [0, 1], or lo > hi."""


class DuplicateSelectionNameError(SelectionError, ValueError):
    """A named selection with this name already exists in the model."""


class UnknownSelectionError(SelectionError, KeyError):
    """No named selection has this name."""


class CurveError(ProcModelError, ValueError):
    """A curve or a curve-shaping request is invalid."""


class DegenerateCurveError(CurveError):
    """A curve has too few or non-finite points, bad knots or no extent."""


class CurveMissError(CurveError):
    """A vertex's displacement line does not meet the curve (on_miss='raise')."""


class SubdivisionError(ProcModelError):
    """Subdivision cannot proceed."""


class ThresholdNotReachedError(SubdivisionError):
    """Refinement stopped at its level limit before reaching the face threshold."""


class MeshTooLargeError(SubdivisionError, ValueError):
    """The result would exceed the face budget; raised before any work."""


class ParameterError(ProcModelError, ValueError):
    """A recipe parameter is out of range or inconsistent with another.

    ``param`` names the parameter (a field of the recipe's ``Params``), so callers
    can point at it without parsing the message, which reads ``"param: reason"``.
    """

    def __init__(self, param: str, reason: str):
        super().__init__(f"{param}: {reason}")
        self.param = param
        self.reason = reason

    def __reduce__(self):  # keep (param, reason) across process pools
        return type(self), (self.param, self.reason)


class ExportError(ProcModelError, ValueError):
    """A model cannot be exported as asked (unknown format, bad metadata or option)."""

"""The outline tables: every part's shaping curves as named numbers (spec §5.4).

One typed table per part. A limb's `Outline` gives, at named stations along it,
its half-width to the sides and its reach to the front and back, as fractions
of a reference half-width that the limb's procedure supplies (the thigh's width
at the hip, the arm's thickness, ...). The torso's table is Algorithm 3's
curves with the paper's control points in place, as fractions of the torso's
bounding box, filled in from the Figure 5 knobs (`TorsoShape`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

Mark = tuple[int, float]  # (segment index, fraction of that segment) from a limb's root


@dataclass(frozen=True)
class Stations:
    """Base of the outline tables: named stations, and one entry per station in
    every other tuple field (checked on construction)."""

    names: tuple[str, ...]
    stations: tuple

    def __post_init__(self) -> None:
        n = len(self.names)
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, tuple) and len(value) != n:
                raise ValueError(f"{f.name}: {len(value)} entries for {n} stations")


@dataclass(frozen=True)
class Outline(Stations):
    """A limb's outline (front and side views) at named stations from its root.

    Attributes
    ----------
    names : (n,) landmarks at the stations
    stations : (n,) `Mark` positions along the limb's segments
    sides : (n,) half-width to either side (for the arm: half its thickness, along y)
    front, back : (n,) reach in front of / behind the centre line (along z)
    """

    stations: tuple[Mark, ...]
    sides: tuple[float, ...]
    front: tuple[float, ...]
    back: tuple[float, ...]

    def scaled(self, across: float, depth: float) -> tuple[np.ndarray, ...]:
        """``(sides, front, back)`` (n,) in metres: fractions times the references
        ``across`` (for `sides`) and ``depth`` (for `front` and `back`)."""
        return (
            across * np.asarray(self.sides),
            depth * np.asarray(self.front),
            depth * np.asarray(self.back),
        )


@dataclass(frozen=True)
class FootOutline(Stations):
    """The foot from the heel back to the toe row, in the top and side views.

    The foot's length is cut at four landmarks into segments: the heel (behind the
    ankle ring), the ankle ring, the midfoot and the ball (the last ring, which widens
    into the toe row). A station is a `Mark` on those segments.

    Attributes
    ----------
    names : (n,) landmarks
    stations : (n,) `Mark` positions: (0 heel, 1 ankle, 2 midfoot, 3 ball; fraction)
    sides : (n,) half-width on either side of the ankle's centre line, a fraction of
        half the ankle's front width (1 at the ankle: the leg's own section stays)
    top : (n,) height of the instep above the sole, a fraction of the ankle's height
        (1 at the ankle, where the shin's ring stays)
    sole : (n,) lift of the sole off the ground, a fraction of the ankle's height
        (the arch: 0 under the heel and the ball)
    """

    stations: tuple[Mark, ...]
    sides: tuple[float, ...]
    top: tuple[float, ...]
    sole: tuple[float, ...]


@dataclass(frozen=True)
class ToeRow:
    """The toes across the front of a foot, from the big toe (medial) outwards.

    Widths are in units of the second toe's width; the toes narrow linearly from
    ``second`` to ``little`` after the big toe, with a ``gap`` between neighbours,
    and a row narrower than ``row`` units is filled by a toeless pad on the lateral
    side. Lengths and heights are fractions of the toe length and of the row height.
    """

    big: float
    second: float
    little: float
    gap: float
    row: float
    lengths: tuple[float, float, float]  # the big toe, the second, the little toe
    heights: tuple[float, float, float]  # the big toe, the second, the little toe
    tip: float  # length of a toe's corners against its middle (the rounded tip)

    def spread(self, n: int, table: tuple[float, float, float]) -> np.ndarray:
        """(n,) values of a (big, second, little) ``table`` for ``n`` toes from the big
        toe: the second to the last toe run linearly from ``second`` to ``little``."""
        big, second, little = table
        return np.concatenate([[big], np.linspace(second, little, max(n - 1, 1))[: n - 1]])

    def widths(self, n: int) -> np.ndarray:
        """(n,) widths of ``n`` toes from the big toe, in units."""
        return self.spread(n, (self.big, self.second, self.little))


# fmt: off
LEG = Outline(  # thigh, shin, ankle ring; reference: half the thigh's width at the hip
    # ANSUR II men: thigh 0.62 m (at the gluteal furrow), knee 0.39, calf 0.39, ankle 0.23;
    # the knee is the narrowest between the thigh and the calf
    names=("hip", "upper thigh", "above the knee", "knee", "calf", "lower calf", "ankle",
           "sole"),
    stations=((0, 0.0), (0, 0.055), (0, 0.82), (0, 1.0), (1, 0.3), (1, 0.62), (1, 1.0), (2, 1.0)),
    sides=(1.0, 0.94, 0.68, 0.58, 0.8, 0.58, 0.41, 0.4),
    front=(1.0, 1.2, 0.8, 0.66, 0.78, 0.58, 0.4, 0.4),  # the ankle's front is the sole's
    back=(1.0, 1.24, 0.8, 0.64, 0.95, 0.66, 0.46, 0.5),
)
FOOT = FootOutline(  # reference: the ankle ring (its front's half-width, its height)
    names=("heel", "ankle back", "ankle front", "arch", "ball", "toe row"),
    stations=((0, 0.0), (1, 0.0), (1, 1.0), (2, 0.5), (3, 0.0), (3, 1.0)),
    sides=(0.85, 1.0, 1.0, 1.08, 1.25, 1.4),
    top=(0.6, 1.0, 1.0, 0.72, 0.5, 0.36),
    sole=(0.0, 0.0, 0.2, 0.16, 0.0, 0.0),
)
TOES = ToeRow(
    big=1.55, second=1.0, little=0.7, gap=0.2, row=5.75,
    lengths=(1.0, 0.97, 0.62), heights=(1.0, 0.85, 0.7), tip=0.7,
)
ARM = Outline(  # T-pose: upper arm, forearm, hand (palm down); reference: half the thickness
    # ANSUR II men: upper arm (biceps) 0.32 m, forearm 0.28 (its fullest, below the elbow),
    # wrist 0.175; the deltoid caps the shoulder and the elbow is narrower than both
    names=("shoulder", "deltoid", "elbow", "forearm", "wrist", "palm", "knuckles"),
    stations=((0, 0.0), (0, 0.2), (0, 1.0), (1, 0.25), (1, 1.0), (2, 0.45), (2, 1.0)),
    sides=(1.0, 1.3, 0.7, 1.0, 0.43, 0.28, 0.26),  # thickness (y)
    front=(1.0, 1.22, 0.76, 1.1, 0.65, 0.9, 0.88),  # width (z), the same to the back
    back=(1.0, 1.22, 0.76, 1.1, 0.65, 0.9, 0.88),
)
NECK = Outline(  # the neck segment; reference: half the neck's width (ANSUR II: 0.38 m round)
    names=("neck base", "chin"),
    stations=((0, 0.0), (1, 0.0)),
    sides=(1.3, 1.06),
    front=(1.3, 1.06),
    back=(1.3, 1.06),
)
HEAD = Outline(  # the head segment; reference: half the head's width / depth
    names=("jaw", "cheek", "temple", "crown", "top"),
    stations=((1, 0.12), (1, 0.35), (1, 0.6), (1, 0.85), (1, 1.0)),
    sides=(0.78, 0.95, 1.0, 0.85, 0.45),
    front=(0.85, 0.95, 0.95, 0.8, 0.4),
    back=(0.75, 1.05, 1.08, 0.9, 0.45),
)
# fmt: on


@dataclass(frozen=True)
class TorsoShape:
    """Outline knobs of the torso curves (Algorithm 3 and Figure 5).

    Attributes
    ----------
    waist, hips : full width at the waist / at the hips, as fractions of the block width
    chest : depth of the chest in front of the centre, as a fraction of the half-depth
    belly : abdomen forward of a flat front, as a fraction of the block depth
    buttocks : buttocks behind a flat back, as a fraction of the block depth
    shoulder_slope : drop of the shoulder tips below the neck base, in metres
    """

    waist: float = 0.72
    hips: float = 0.86
    chest: float = 1.0
    belly: float = 0.0
    buttocks: float = 0.1
    shoulder_slope: float = 0.03


@dataclass(frozen=True)
class Profile(Stations):
    """One outline curve: distances from the centre line at named stations.

    Attributes
    ----------
    names : (n,) landmarks
    stations : (n,) fractions of the part's height from its bottom (the crotch)
    widths : (n,) distances, fractions of the part's half-extent across
    """

    stations: tuple[float, ...]
    widths: tuple[float, ...]


@dataclass(frozen=True)
class TorsoOutline:
    """Algorithm 3's torso curves, as fractions of the torso's bounding box.

    Attributes
    ----------
    sides : front view, the half-width on either side
    front, back : side view, the reach in front of and behind the centre
    section_corner, section_middle : top view, the reach to the front and back at the
        torso's sides and at its centre line (the cross-section reads round)
    """

    sides: Profile
    front: Profile
    back: Profile
    section_corner: float = 0.8
    section_middle: float = 1.2


def torso_outline(shape: TorsoShape) -> TorsoOutline:
    """The torso's curves for the knobs of ``shape`` (spec §5.4).

    The seed shapes each side to a quadratic Bézier through CP1 = (maxX, maxY),
    CP2 = (maxX − 0.15·minMax, maxY/2) and CP3 = (maxX − 0.1·minMax, minY), with
    ``minMax`` read as the width W. In half-widths from the centre line those are
    1.0 at the top, 1 − 2·0.15 = 0.70 at mid-height and 1 − 2·0.1 = 0.80 at the
    bottom: the ``sides`` stations "shoulders (CP1)", "waist (CP2)" and "crotch (CP3)",
    whose widths here are the knobs ``waist`` (0.72 by default) and ``hips`` (0.86).
    Stations between them keep the hips full, the waist long and the chest broad
    where the arms attach; the front and back curves carry the Figure 5 knobs
    ``belly`` and ``buttocks``.
    """
    belly, seat, chest = shape.belly, shape.buttocks, shape.chest
    # fmt: off
    return TorsoOutline(
        sides=Profile(
            names=("crotch (CP3)", "hips", "lower waist", "waist (CP2)", "chest", "armpits",
                   "shoulders (CP1)"),
            stations=(0.0, 0.15, 0.36, 0.5, 0.7, 0.86, 1.0),
            widths=(shape.hips, shape.hips, shape.waist, shape.waist, 0.93, 1.0, 1.0),
        ),
        front=Profile(
            # the chest's fullest at the nipple line (the second head mark, 3/4 up the
            # torso), falling in under it to the belly and above it to the collarbones
            names=("crotch", "lower belly", "belly", "under the chest", "chest",
                   "upper chest", "neck base"),
            stations=(0.0, 0.2, 0.42, 0.6, 0.75, 0.88, 1.0),
            widths=(0.7, 0.66 + belly * 1.2, 0.6 + belly * 2, 0.62 + 0.2 * chest + belly,
                    chest, 0.86 * chest, 0.5),
        ),
        back=Profile(
            # the shoulder blades stand out behind the ribs, above the small of the back
            names=("crotch", "buttocks", "small of the back", "back", "shoulder blades",
                   "upper back", "neck base"),
            stations=(0.0, 0.12, 0.38, 0.58, 0.78, 0.9, 1.0),
            widths=(0.9, 0.72 + seat * 2, 0.55, 0.66, 0.84, 0.8, 0.55),
        ),
    )
    # fmt: on

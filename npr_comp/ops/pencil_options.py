"""The option groups of :func:`~npr_comp.ops.pencil.pencil_drawing`: one frozen dataclass per step (seed §4.1).

:class:`TonalArtMap` holds the hatching textures (stroke accumulation, eq 16, Fig. 25–26);
:class:`Hatching` how the tone picks their levels (Lee's square root, Lake's intervals) and how they
are projected through the screen and rotated to follow the form (Fig. 27, 32); :class:`PencilPaper`
the paper (its procedural height, its normal map) and its interaction with the strokes (eq 17);
:class:`PencilComposite` the graphite laid over the paper (Fig. 34). Each checks its values when it
is made, with messages named after the Pencil node's knobs (``paper_bump``, ``paper_interaction``);
the node builds them from its flat knobs (:class:`~npr_comp.registry.ParamGroup`), and
:func:`pencil_options` builds them from those knob names for a library caller.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParamError
from .anchor import ANCHORS
from .checks import check_choice, check_integer, option_groups

__all__ = ["TonalArtMap", "Hatching", "PencilPaper", "PencilComposite", "pencil_options", "HATCH_DIRECTIONS", "HATCH_ANCHORS",
           "PAPER_INTERACTIONS"]

#: Stroke direction modes of :func:`~npr_comp.ops.pencil.hatch_angles`.
HATCH_DIRECTIONS = ("screen", "normal", "tangent", "curvature")
#: Where the hatching textures are fixed (:class:`Hatching`'s ``anchor``): on the screen or on the surfaces
#: (:data:`npr_comp.ops.anchor.ANCHORS`).
HATCH_ANCHORS = ANCHORS
#: Eq 17's forms (:class:`PencilPaper`'s ``interaction``, the Pencil node's ``paper_interaction``):
#: ``graphite`` scales the paper's relief by the graphite present, ``literal`` is the seed's.
PAPER_INTERACTIONS = ("graphite", "literal")






def _rgb(name: str, v: Any) -> tuple[float, float, float]:
    """A colour as 3 finite floats: one number (grey), or 3 or 4 numbers (a 4th, alpha, is ignored)."""
    try:
        c = [float(x) for x in np.asarray(v, np.float64).reshape(-1)]
    except (TypeError, ValueError):
        c = []
    if len(c) == 1:
        c *= 3
    if len(c) not in (3, 4) or not all(math.isfinite(x) for x in c):
        raise ParamError(f"{name} must be a number or 3 (or 4) finite numbers (linear RGB), got {v!r}")
    return (c[0], c[1], c[2])


@dataclass(frozen=True)
class TonalArtMap:
    """The hatching textures (a tonal art map, :func:`~npr_comp.ops.pencil.tonal_art_map`; eq 16, Fig. 25–26).

    Parameters
    ----------
    levels : int
        Number of levels, in [2, 32] (level 0 is white paper).
    alpha_b : float
        Eq 16's ``α_b``: darkening of each stroke over the current tone, in (0, 1].
    stroke_length : float
        Mean stroke length, texels, >= 2 (capped at ``texture_size``).
    stroke_width : float
        Stroke thickness, texels, in [0.25, 16].
    cross_levels : int
        Darkest levels with cross-hatching, >= 0 (capped at ``levels - 1``).
    darkest : float
        Mean tone of the darkest level, in (0, 1).
    texture_size : int
        Texture size, texels, in [16, 2048].

    Examples
    --------
    >>> TonalArtMap(levels=5).levels
    5
    >>> TonalArtMap(darkest=1.0)
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: darkest must be in (0, 1), got 1.0
    """

    levels: int = 7
    alpha_b: float = 0.7
    stroke_length: float = 40.0
    stroke_width: float = 1.2
    cross_levels: int = 2
    darkest: float = 0.15
    texture_size: int = 256

    def __post_init__(self) -> None:
        check_integer("levels", self.levels, 2, 32)
        if not 0 < self.alpha_b <= 1:
            raise ParamError(f"alpha_b must be in (0, 1], got {self.alpha_b}")
        if not (self.stroke_length >= 2 and math.isfinite(self.stroke_length)):
            raise ParamError(f"stroke_length must be >= 2 texels, got {self.stroke_length}")
        if not 0.25 <= self.stroke_width <= 16:
            raise ParamError(f"stroke_width must be in [0.25, 16] texels, got {self.stroke_width}")
        check_integer("cross_levels", self.cross_levels, 0)
        if not 0 < self.darkest < 1:
            raise ParamError(f"darkest must be in (0, 1), got {self.darkest}")
        check_integer("texture_size", self.texture_size, 16, 2048)


@dataclass(frozen=True)
class Hatching:
    """How the tone picks levels and how the textures are laid on screen (:func:`~npr_comp.ops.pencil.hatching`).

    Parameters
    ----------
    sqrt_adjust : bool
        Lee's square-root adjustment of the decision parameter
        (:func:`~npr_comp.ops.pencil.pencil_levels`).
    quantize : bool
        Hard level intervals (Lake); False: blend the two nearest levels.
    scale : float
        Screen pixels per texel, > 0.
    direction : str
        Stroke direction, one of :data:`HATCH_DIRECTIONS`
        (:func:`~npr_comp.ops.pencil.hatch_angles`; ``screen`` without normals).
    angle : float
        Stroke angle offset, degrees (the angle itself for ``screen``).
    directions : int
        Rotated texture copies blended per pixel (Fig. 32), in [1, 8].
    anchor : str
        One of :data:`HATCH_ANCHORS`: ``screen``, the textures projected through the screen
        (Lake; they stay put while the scene moves); ``surface``, anchored on the surfaces by
        their world position, ``scale`` pixels per texel kept by levels of detail in depth
        (:func:`~npr_comp.ops.anchor.surface_layers`; needs a
        :class:`~npr_comp.ops.anchor.SurfaceFrame`).
    anchor_depth : float
        ``surface``: the depth, world units, at which a texel is exactly ``scale`` pixels (> 0; only
        its place within a level of detail matters).

    Examples
    --------
    >>> Hatching(anchor="surface").anchor
    'surface'
    >>> Hatching(direction="diagonal")
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: direction must be one of screen, normal, tangent, curvature, got 'diagonal'
    """

    sqrt_adjust: bool = True
    quantize: bool = False
    scale: float = 1.0
    direction: str = "curvature"
    angle: float = 45.0
    directions: int = 3
    anchor: str = "screen"
    anchor_depth: float = 10.0

    def __post_init__(self) -> None:
        if not (self.scale > 0 and math.isfinite(self.scale)):
            raise ParamError(f"scale must be > 0, got {self.scale}")
        check_choice("direction", self.direction, HATCH_DIRECTIONS)
        check_choice("anchor", self.anchor, HATCH_ANCHORS)
        if not (self.anchor_depth > 0 and math.isfinite(self.anchor_depth)):
            raise ParamError(f"anchor_depth must be > 0, got {self.anchor_depth}")
        if not math.isfinite(self.angle):
            raise ParamError(f"angle must be finite, got {self.angle}")
        check_integer("directions", self.directions, 1, 8)


@dataclass(frozen=True)
class PencilPaper:
    """The paper and its interaction with the strokes (seed §4.1, eq 17, Fig. 33).

    Parameters
    ----------
    scale : float
        Grain size of the procedural paper (:func:`~npr_comp.ops.pencil.pencil_paper`), > 0. The Pencil
        node's ``paper_scale``.
    fibres : float
        Fibre streaks of the procedural paper, >= 0. The node's ``paper_fibres``.
    bump : float
        Strength of the paper normal map (:func:`~npr_comp.ops.pencil.pencil_paper_normals`), >= 0.
        The node's ``paper_bump``.
    alpha_p : float
        Eq 17's ``α_p``, >= 0 (:func:`~npr_comp.ops.pencil.pencil_paper_interaction`).
    interaction : str
        One of :data:`PAPER_INTERACTIONS`: ``graphite``, the paper's relief only
        where there is graphite; ``literal``, the seed's ``c_t + α_p (d·n)``
        everywhere. The node's ``paper_interaction``.
    anchor : str
        One of :data:`HATCH_ANCHORS`: where the paper's grain is fixed: ``screen`` (the sheet),
        or ``surface`` (on the surfaces, mirror-tiled through
        :func:`~npr_comp.ops.anchor.surface_layers` at one pixel a texel at the hatching's
        ``anchor_depth``; the background keeps the sheet's). The node's ``paper_anchor``.

    Examples
    --------
    >>> PencilPaper(interaction="literal").graphite_only
    False
    >>> PencilPaper(bump=-1)
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: paper_bump must be >= 0, got -1
    """

    scale: float = 1.0
    fibres: float = 0.5
    bump: float = 6.0
    alpha_p: float = 0.35
    interaction: str = "graphite"
    anchor: str = "screen"

    #: The Pencil node's knob of each field.
    KNOBS = {"scale": "paper_scale", "fibres": "paper_fibres", "bump": "paper_bump",
             "interaction": "paper_interaction", "anchor": "paper_anchor"}

    def __post_init__(self) -> None:
        if not (self.scale > 0 and math.isfinite(self.scale)):
            raise ParamError(f"paper_scale must be > 0, got {self.scale}")
        if not (self.fibres >= 0 and math.isfinite(self.fibres)):
            raise ParamError(f"paper_fibres must be >= 0, got {self.fibres}")
        if not (self.bump >= 0 and math.isfinite(self.bump)):
            raise ParamError(f"paper_bump must be >= 0, got {self.bump}")
        if not (self.alpha_p >= 0 and math.isfinite(self.alpha_p)):
            raise ParamError(f"alpha_p must be >= 0, got {self.alpha_p}")
        check_choice("paper_interaction", self.interaction, PAPER_INTERACTIONS)
        check_choice("paper_anchor", self.anchor, HATCH_ANCHORS)

    @property
    def graphite_only(self) -> bool:
        """Eq 17 scaled by the graphite present (``interaction == "graphite"``)."""
        return self.interaction == "graphite"


@dataclass(frozen=True)
class PencilComposite:
    """The graphite laid over the paper (:func:`~npr_comp.ops.pencil.pencil_composite`, Fig. 34).

    Parameters
    ----------
    grain : float
        How much the paper's valleys darken it, in [0, 1].
    paper_color, pencil_color : float or sequence of 3 or 4 float
        Paper colour and graphite colour at full darkness, linear RGB
        (stored as 3 floats; a 4th number, alpha, is ignored).

    Examples
    --------
    >>> PencilComposite(paper_color=[1, 0.9, 0.8, 1]).paper_color
    (1.0, 0.9, 0.8)
    """

    grain: float = 0.12
    paper_color: Sequence[float] = (0.95, 0.93, 0.88)
    pencil_color: Sequence[float] = (0.1, 0.1, 0.12)

    def __post_init__(self) -> None:
        if not 0 <= self.grain <= 1:
            raise ParamError(f"grain must be in [0, 1], got {self.grain}")
        object.__setattr__(self, "paper_color", _rgb("paper_color", self.paper_color))
        object.__setattr__(self, "pencil_color", _rgb("pencil_color", self.pencil_color))


def pencil_options(**knobs: Any) -> tuple[TonalArtMap, Hatching, PencilPaper, PencilComposite]:
    """The four option objects of :func:`~npr_comp.ops.pencil.pencil_drawing` from flat keywords.

    The keywords are the Pencil node's knob names (``levels``,
    ``stroke_length``, ``direction``, ``paper_bump``, ``paper_interaction``,
    ``grain``, ...) and the former keyword of ``pencil_drawing``,
    ``graphite_only`` (True: ``paper_interaction="graphite"``, False:
    ``"literal"``): settings copied from a graph, or a call written for the
    former signature, in one call. Unset ones keep their defaults (the
    node's). The node's knobs that make the tone (``tone``, ``ambient``,
    ``light_direction``, ...) and ``seed`` (a keyword of ``pencil_drawing``)
    are refused.

    Raises
    ------
    ParamError
        A keyword that is none of these (with a did-you-mean), or a value a group refuses.

    Examples
    --------
    >>> tam, hatch, paper, composite = pencil_options(levels=5, direction="screen", paper_bump=2.0,
    ...                                               graphite_only=False)
    >>> tam.levels, hatch.direction, paper.bump, paper.interaction, composite.grain
    (5, 'screen', 2.0, 'literal', 0.12)
    """
    return option_groups(  # type: ignore[return-value]
        knobs, (TonalArtMap, Hatching, PencilPaper, PencilComposite), what="pencil_drawing option",
        names={(PencilPaper, f): k for f, k in PencilPaper.KNOBS.items()},
        aliases={"graphite_only": ("paper_interaction", lambda v: "graphite" if v else "literal")})

"""The option groups of :func:`~npr_comp.ops.styles.spawn`: one frozen dataclass per step of Spindler et al.'s Spawn look.

:class:`SoftCel` holds the soft cel shading with pseudo edges (seed
§4.2.1, Fig. 46: the bands, their gradients and the thin dark intervals
between them, :func:`~npr_comp.ops.styles.soft_cel_ramp`);
:class:`RampHatching` the ramp hatching with pseudo edges (Fig. 47:
iso-``L·N`` ink lines in the darks, :func:`~npr_comp.ops.styles.hatch_ramp`).
Each checks its values when it is made, with the messages the Spawn node's
``validate`` shows (named after the node's knobs: ``levels``,
``hatch_width``); the node builds them from its flat knobs
(:class:`~npr_comp.registry.ParamGroup`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParamError
from .checks import option_groups
from .ramps import color4

__all__ = ["SoftCel", "RampHatching", "spawn_options", "SPAWN_HATCHING"]

#: Hatching modes of :func:`~npr_comp.ops.styles.spawn` (:attr:`RampHatching.mode`).
SPAWN_HATCHING = ("none", "lines", "cross")


def _level(v: Any) -> float | tuple[float, ...]:
    """A band level as given: one number (grey), or a tuple of its numbers (RGB)."""
    if isinstance(v, (int, float, np.number)) and not isinstance(v, bool):
        return float(v)
    return tuple(float(x) for x in np.asarray(v, np.float64).ravel())


@dataclass(frozen=True)
class SoftCel:
    """Soft cel shading with pseudo edges (seed §4.2.1, Fig. 46; :func:`~npr_comp.ops.styles.soft_cel_ramp`).

    ``len(levels)`` bands spread uniformly over ``L·N`` in [0, 1]; each but
    the last is solid for ``1 - gradient`` of its width, then a gradient to
    the next band; with ``pseudo_edges`` a thin interval of ``edge_color``
    (``edge_width`` wide) separates each solid part from its gradient. The
    rule that a pseudo edge fits inside a gradient (``edge_width <
    gradient / len(levels)``) is checked where the ramp is made (the Spawn
    node: unless a custom ramp replaces it).

    Parameters
    ----------
    levels : sequence
        Band colours, darkest first: grey numbers or RGB triples (stored as
        a tuple of floats and tuples); at least one.
    gradient : float
        Fraction of each band given to the gradient, in [0, 1).
    pseudo_edges : bool
        Insert the thin dark intervals.
    edge_width : float
        Width of a pseudo edge in ``L·N`` units, > 0 with ``pseudo_edges``.
    edge_color : float or 3 floats
        Colour of the pseudo edges, linear RGB (a 4th number is dropped);
        stored as 3 floats.
    edge_max_width : float
        The widest a pseudo edge is drawn, in pixels, >= 0 (0: no limit; see
        :func:`~npr_comp.ops.styles.spawn`).

    Examples
    --------
    >>> SoftCel(levels=[0.2, 1], edge_color=0.1)
    SoftCel(levels=(0.2, 1.0), gradient=0.4, pseudo_edges=True, edge_width=0.02, edge_color=(0.1, 0.1, 0.1), edge_max_width=0.0)
    >>> SoftCel(levels=[])
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: levels: give at least one band level
    """

    levels: Sequence[Any] = (0.22, 0.5, 0.78, 1.0)
    gradient: float = 0.4
    pseudo_edges: bool = True
    edge_width: float = 0.02
    edge_color: Any = (0.0, 0.0, 0.0)
    edge_max_width: float = 0.0

    def __post_init__(self) -> None:
        levels = tuple(_level(v) for v in self.levels)
        if not levels:
            raise ParamError("levels: give at least one band level")
        for k, v in enumerate(levels):
            color4(v, f"levels[{k}]")
        object.__setattr__(self, "levels", levels)
        object.__setattr__(self, "edge_color", color4(self.edge_color, "edge_color")[:3])
        if not 0 <= self.gradient < 1:
            raise ParamError(f"gradient must be in [0, 1), got {self.gradient}")
        if self.pseudo_edges and not (self.edge_width > 0 and math.isfinite(self.edge_width)):
            raise ParamError(f"edge_width must be > 0 with pseudo edges, got {self.edge_width}")
        if not self.edge_max_width >= 0:
            raise ParamError(f"edge_max_width must be >= 0 pixels, got {self.edge_max_width}")


@dataclass(frozen=True)
class RampHatching:
    """Ramp hatching with pseudo edges (seed §4.2.1, Fig. 47; :func:`~npr_comp.ops.styles.hatch_ramp`).

    ``lines`` iso-``L·N`` ink lines of ``width`` evenly spaced below
    ``limit``; ``cross`` adds a second family from a rotated light where
    ``L·N < limit / 2``. The line rules are checked only when hatching is on
    (``mode`` not ``none``: the other fields are unused then).

    Parameters
    ----------
    mode : str
        One of :data:`SPAWN_HATCHING`: ``none``, ``lines``, ``cross``. The
        Spawn node's ``hatching``.
    lines : int
        Number of hatching lines over ``[0, limit]``, >= 1. The node's ``hatch_lines``.
    width : float
        Line width in ``L·N`` units, in ``(0, limit / lines)`` (the line
        spacing). The node's ``hatch_width``.
    limit : float
        No hatching above this ``L·N``, in (0, 1]. The node's ``hatch_limit``.
    max_width : float
        Widest a hatching line is drawn on screen, pixels (0: no limit; the
        node's ``hatch_max_width``). A line is an interval of ``L·N``, so it
        is ``width / |∇L·N|`` pixels wide: around an extremum or a saddle of
        the lighting (where the lines of a torus meet) it would swell into
        an ink blot. Limited, its ink fades out (a one-pixel ramp) from
        ``max_width / 2`` pixels off its centre line
        (:func:`~npr_comp.ops.styles.cap_hatch_width`).

    Examples
    --------
    >>> RampHatching(mode="lines", lines=6).width
    0.018
    >>> RampHatching(mode="lines", lines=200)
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: hatch_width: 0.018 must be below hatch_limit / hatch_lines = 0.0025 (the line spacing; hatch_limit 0.5, hatch_lines 200)
    """

    mode: str = "none"
    lines: int = 7
    width: float = 0.018
    limit: float = 0.5
    max_width: float = 0.0

    #: The Spawn node's knob of each field.
    KNOBS = {"mode": "hatching", "lines": "hatch_lines", "width": "hatch_width", "limit": "hatch_limit",
             "max_width": "hatch_max_width"}

    def __post_init__(self) -> None:
        if self.mode not in SPAWN_HATCHING:
            raise ParamError(f"hatching must be one of {', '.join(SPAWN_HATCHING)}; got {self.mode!r}")
        if not self.max_width >= 0:
            raise ParamError(f"hatch_max_width must be >= 0 pixels, got {self.max_width}")
        if self.mode == "none":
            return
        if not self.lines >= 1:
            raise ParamError(f"hatch_lines must be >= 1, got {self.lines}")
        if not 0 < self.limit <= 1:
            raise ParamError(f"hatch_limit must be in (0, 1], got {self.limit}")
        spacing = self.limit / self.lines  # as hatch_ramp computes it
        if not 0 < self.width < spacing:
            raise ParamError(f"hatch_width: {self.width} must be below hatch_limit / hatch_lines = {spacing:.4g} "
                             f"(the line spacing; hatch_limit {self.limit}, hatch_lines {self.lines})")


def spawn_options(**knobs: Any) -> tuple[SoftCel, RampHatching]:
    """The two option objects of :func:`~npr_comp.ops.styles.spawn` from flat keywords.

    The keywords are the Spawn node's knob names (``levels``, ``gradient``,
    ``pseudo_edges``, ``edge_width``, ``edge_color``, ``edge_max_width``,
    ``hatching``, ``hatch_lines``, ``hatch_width``, ``hatch_limit``,
    ``hatch_max_width``), which
    were also the former keywords of ``spawn``: settings copied from a graph,
    or a call written for the former signature, in one call. Unset ones keep
    the op's defaults (not all the node's: ``edge_max_width`` is 0 here).

    Raises
    ------
    ParamError
        A keyword that is none of these (with a did-you-mean), or a value a group refuses.

    Examples
    --------
    >>> cel, hatching = spawn_options(levels=[0.3, 1.0], edge_max_width=3, hatching="cross", hatch_lines=4)
    >>> cel.levels, cel.edge_max_width, hatching.mode, hatching.lines
    ((0.3, 1.0), 3, 'cross', 4)
    >>> spawn_options(hatch_line=4)
    Traceback (most recent call last):
    ...
    npr_comp.errors.ParamError: hatch_line: no such spawn option (did you mean 'hatch_lines'?)
    """
    return option_groups(knobs, (SoftCel, RampHatching), what="spawn option",  # type: ignore[return-value]
                         names={(RampHatching, f): k for f, k in RampHatching.KNOBS.items()})

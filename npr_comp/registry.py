"""Node types: typed inputs, typed params, outputs, and the registry of them.

A node type is declared by decorating a function with :func:`node`::

    @node(
        "Grade",
        inputs=[Input("image", needs=("beauty",))],
        params=[Param.float("gain", 1.0, min=0.0, doc="Multiplier.")],
        produces=("beauty",),
        category="color",
    )
    def grade(ctx: Context, image: Image, *, gain: float) -> Image:
        ...

The function receives a :class:`Context`, one :class:`~npr_comp.image.Image`
per connected input (``None`` for an unconnected optional input) and every
param as a keyword argument, already validated and resolved; knobs named in
a :class:`ParamGroup` come together instead, as one frozen dataclass (the
options object the op takes), while the graph document, validation and the
docs keep seeing them as flat knobs. It returns an Image. Declaration mistakes (a param missing from the signature, a default
outside its range, a duplicate name) raise :class:`TypeError` at import,
never at render time.

*Needs* declare what a node reads from each input: AOV role names (see
:data:`npr_comp.image.ROLES`) or plain channel names. The evaluator uses them,
together with ``produces`` and ``passthrough``, to work out which channels a
``Read`` node must load: only those that some node downstream consumes.
"""

from __future__ import annotations

import copy
import inspect
import json
import logging
import math
import os
import threading
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .animation import Keys, is_animated, parse_animation, value_at
from .errors import ParamError, did_you_mean, one_line
from .io.jsonfile import MAX_DEPTH, JSONLimitError, json_depth, loads_strict, path_part

__all__ = [
    "Param",
    "ParamGroup",
    "Input",
    "NodeType",
    "Context",
    "node",
    "registry",
    "get",
    "ALL",
    "CAMERA",
    "CheckFn",
]

log = logging.getLogger("npr_comp")

#: Sentinel need meaning "every channel of the input".
ALL = "*"
#: Need meaning "the camera, when the source can tell it": a node that uses the camera (world-space normals
#: and lights, view vectors) lists it, and a Read of a file without camera matrices recovers one from its
#: position pass. Never an error when absent.
CAMERA = "@camera"

_PARAM_TYPES = ("float", "int", "bool", "str", "choice", "color", "floats", "json", "path", "channels")


def _fmt(v: Any, limit: int = 80) -> str:
    """A value for a message: JSON, abbreviated past ``limit`` characters (a 400-digit integer stays short).

    Examples
    --------
    >>> _fmt(10**400)
    '1000000000...(401 digits)'
    >>> _fmt([1, 2])
    '[1, 2]'
    """
    if isinstance(v, int) and not isinstance(v, bool) and abs(v) >= 10**30:
        digits = len(str(abs(v)))
        return f"{'-' if v < 0 else ''}{str(abs(v))[:10]}...({digits} digits)"
    try:
        s = json.dumps(v)
    except (TypeError, ValueError, RecursionError):
        s = repr(v) if not isinstance(v, (list, dict, tuple)) else f"<{type(v).__name__}>"
    return s if len(s) <= limit else f"{s[:limit]}...({len(s)} characters)"


def _range_text(lo: float | None, hi: float | None) -> str:
    return f"[{'-inf' if lo is None else _fmt(lo)}, {'inf' if hi is None else _fmt(hi)}]"


#: Largest magnitude of an int knob (a C int64, what numpy and OpenCV take).
INT_LIMIT = 2**63 - 1


@dataclass(frozen=True)
class Param:
    """A typed node parameter (a *knob*, in Nuke's words).

    Parameters
    ----------
    name : str
        Knob name (snake_case).
    type : str
        One of ``float``, ``int``, ``bool``, ``str``, ``choice``, ``color``
        (a scalar or 3/4 floats, stored as a list of 4), ``floats`` (a list of
        numbers), ``json`` (any JSON value: ramps, id maps), ``path`` (a file
        path or frame pattern, resolved against the graph file's folder),
        ``channels`` (channel or role names, a list or a comma string).
    default : Any
        Default value (must itself be valid).
    min, max : float, optional
        Inclusive range for numbers (for ``floats`` and ``color``: per element).
    choices : tuple of str, optional
        Allowed values for ``choice``.
    unit : str
        Unit of the value (``"px"``, ``"deg"``, ``"world"``, ...), for docs.
    doc : str
        One-line description.
    pixel_sized : bool or callable
        The value is a length in pixels of a frame of the graph's reference
        height (``reference_height``, default 1080): the evaluator scales it
        by frame height / reference height before the node runs, as Nuke's
        proxy scaling does, unless the node lists it in ``absolute_pixels``.
        A callable of the resolved params says when (e.g. not when another
        knob puts the value in world units).
    """

    name: str
    type: str
    default: Any
    min: float | None = None
    max: float | None = None
    choices: tuple[str, ...] | None = None
    unit: str = ""
    doc: str = ""
    pixel_sized: bool | Callable[[Mapping[str, Any]], bool] = False
    nullable: bool = False
    validator: Callable[[Any, str], Any] | None = None
    aliases: tuple[str, ...] = ()
    animatable: bool = True

    # -- constructors --------------------------------------------------------
    @classmethod
    def float(cls, name: str, default: float, *, min: float | None = None, max: float | None = None,
              unit: str = "", doc: str = "", pixel_sized: bool | Callable[[Mapping[str, Any]], bool] = False) -> "Param":
        return cls(name, "float", default, min=min, max=max, unit=unit, doc=doc, pixel_sized=pixel_sized)

    @classmethod
    def int(cls, name: str, default: int, *, min: float | None = None, max: float | None = None,
            unit: str = "", doc: str = "", pixel_sized: bool = False) -> "Param":
        return cls(name, "int", default, min=min, max=max, unit=unit, doc=doc, pixel_sized=pixel_sized)

    @classmethod
    def bool(cls, name: str, default: bool, *, doc: str = "") -> "Param":
        return cls(name, "bool", default, doc=doc)

    @classmethod
    def str(cls, name: str, default: str, *, doc: str = "", nullable: bool = False) -> "Param":
        return cls(name, "str", default, doc=doc, nullable=nullable)

    @classmethod
    def choice(cls, name: str, default: str, choices: Sequence[str], *, doc: str = "") -> "Param":
        return cls(name, "choice", default, choices=tuple(choices), doc=doc)

    @classmethod
    def color(cls, name: str, default: Sequence[float] | float, *, min: float | None = None,
              max: float | None = None, doc: str = "") -> "Param":
        return cls(name, "color", default, min=min, max=max, doc=doc)

    @classmethod
    def floats(cls, name: str, default: Sequence[float], *, min: float | None = None,
               max: float | None = None, unit: str = "", doc: str = "") -> "Param":
        return cls(name, "floats", list(default), min=min, max=max, unit=unit, doc=doc)

    @classmethod
    def json(cls, name: str, default: Any, *, doc: str = "") -> "Param":
        return cls(name, "json", default, doc=doc, nullable=True)

    @classmethod
    def path(cls, name: str, default: str = "", *, doc: str = "") -> "Param":
        return cls(name, "path", default, doc=doc)

    @classmethod
    def channels(cls, name: str, default: Sequence[str] | str, *, doc: str = "") -> "Param":
        return cls(name, "channels", default, doc=doc)

    def with_check(self, validator: Callable[[Any, str], Any]) -> "Param":
        """This param with an extra check run after the type check, at validation time.

        ``validator(value, label)`` returns the (possibly normalised) value or
        raises :class:`ParamError` naming the label, the value and what is allowed.
        """
        from dataclasses import replace

        return replace(self, validator=validator)

    def not_animatable(self) -> "Param":
        """This (number) param, refusing keys and expressions: one value for the whole run (e.g. a time
        offset, from which the frames each frame reads are planned)."""
        from dataclasses import replace

        return replace(self, animatable=False)

    def with_aliases(self, *old: str) -> "Param":
        """This param, also accepted under ``old`` names (a knob renamed: saved graphs, scripts and
        ``--set`` keep working with the old name; the node function gets the new one)."""
        from dataclasses import replace

        return replace(self, aliases=tuple(self.aliases) + tuple(old))

    # -- checking ------------------------------------------------------------
    def check(self, value: Any, where: str = "") -> Any:
        """Validate and normalise a value (type, range, choices, then the extra check).

        Parameters
        ----------
        value : Any
            The value as given (JSON-like).
        where : str
            A prefix for the error message (e.g. ``"nodes.edges.params.threshold"``).

        Returns
        -------
        Any
            The normalised value (ints for ``int``, lists of 4 floats for ``color``...).

        Raises
        ------
        ParamError
            With the knob, the value and what was expected.
        """
        if self.type in ("float", "int") and is_animated(value):
            if not self.animatable:
                raise ParamError(f"{where or self.name}: this knob cannot be animated (one value for the whole run), "
                                 f"got {json.dumps(value, default=str)}")
            return self._check_animation(value, where)
        v = self._check_type(value, where)
        if self.validator is not None and v is not None:
            v = self.validator(v, where or self.name)
        return v

    def _check_animation(self, value: Any, where: str = "") -> dict[str, Any]:
        """An animated number (:mod:`npr_comp.animation`): its form, and each key's value against the range."""
        label = where or self.name
        anim = parse_animation(value, f"{label}: ")
        if isinstance(anim, Keys):
            for f, v in zip(anim.frames, anim.values):
                self.check(v if self.type == "float" else round(v), f"{label} key at frame {f:g}")
        return anim.to_json()

    def value_at(self, value: Any, frame: float | None, where: str = "") -> Any:
        """``value`` at ``frame``, unchecked: an animation's value there (an int knob's rounded); else ``value``."""
        if not (self.type in ("float", "int") and is_animated(value)):
            return value
        v = value_at(parse_animation(value, f"{where or self.name}: "), frame)
        return v if self.type == "float" else round(v)

    def at_frame(self, value: Any, frame: int | None, where: str = "") -> Any:
        """``value`` at ``frame``: an animation's value there, checked (an int knob's rounded); else ``value``."""
        if not (self.type in ("float", "int") and is_animated(value)):
            return value
        return self.check(self.value_at(value, frame, where), f"{where or self.name} (animated)")

    def _check_type(self, value: Any, where: str = "") -> Any:
        label = where or self.name
        if value is None and self.nullable:
            return None
        t = self.type
        if t == "float":
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParamError(f"{label}: expected a number, got {_fmt(value)}")
            if isinstance(value, float) and math.isnan(value):
                raise ParamError(f"{label}: NaN is not allowed")
            if isinstance(value, float) and math.isinf(value):
                raise ParamError(f"{label}: expected a finite number, got {value}")
            return self._float(value, label)
        if t == "int":
            if isinstance(value, bool) or not isinstance(value, (int, float)) or (
                isinstance(value, float) and not value.is_integer()
            ):
                raise ParamError(f"{label}: expected an integer, got {_fmt(value)}")
            v = self._range(int(value), label)
            if abs(v) > INT_LIMIT:
                raise ParamError(f"{label}: {_fmt(v)} is out of range {_range_text(-INT_LIMIT, INT_LIMIT)}")
            return v
        if t == "bool":
            if not isinstance(value, bool):
                raise ParamError(f"{label}: expected true or false, got {_fmt(value)}")
            return value
        if t in ("str", "path"):
            if not isinstance(value, str):
                raise ParamError(f"{label}: expected a string, got {_fmt(value)}")
            return value
        if t == "choice":
            assert self.choices is not None
            if value not in self.choices:
                raise ParamError(
                    f"{label}: {_fmt(value)} is not one of {', '.join(self.choices)}{did_you_mean(value, self.choices)}"
                )
            return value
        if t == "color":
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                vals = [value] * 3 + [1.0]
            elif isinstance(value, (list, tuple)) and len(value) in (3, 4) and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in value
            ):
                vals = list(value) + ([1.0] if len(value) == 3 else [])
            else:
                raise ParamError(f"{label}: expected a number or a list of 3 or 4 numbers, got {_fmt(value)}")
            return [self._float(v, label) for v in vals]
        if t == "floats":
            if not isinstance(value, (list, tuple)) or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in value
            ):
                raise ParamError(f"{label}: expected a list of numbers, got {_fmt(value)}")
            return [self._float(x, label) for x in value]
        if t == "channels":
            if isinstance(value, str):
                return [c.strip() for c in value.split(",") if c.strip()]
            if isinstance(value, (list, tuple)) and all(isinstance(x, str) for x in value):
                return list(value)
            raise ParamError(f"{label}: expected channel names (a list or a comma string), got {_fmt(value)}")
        if t == "json":
            if json_depth(value) > MAX_DEPTH:
                raise ParamError(f"{label}: nested deeper than {MAX_DEPTH} levels of arrays and objects")
            return copy.deepcopy(value)
        raise AssertionError(t)

    def _range(self, v: float, label: str) -> Any:
        lo, hi = self.min, self.max
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise ParamError(f"{label}: {_fmt(v)} is out of range {_range_text(lo, hi)}")
        return v

    def _float(self, x: float, label: str) -> float:
        """A number as a float within the range; an integer too large for a float is refused, not an OverflowError.

        A number too large for a float is range-checked as given (Python
        compares a huge integer with a float exactly), so a 400-digit integer
        reads as out of range, abbreviated, when the knob has a range.
        """
        try:
            v = float(x)
        except OverflowError:
            self._range(x, label)  # out of a declared range: say so, with the number (abbreviated) as given
            raise ParamError(f"{label}: {_fmt(x)} is out of range {_range_text(self.min, self.max)} "
                             f"(too large for a float)") from None
        return self._range(v, label)

    def parse(self, text: str, where: str = "") -> Any:
        """Parse a command-line string (``--set node.knob=VALUE``) and check it.

        JSON first (numbers, ``[lists]``, ``true``/``false``, ``{objects}``);
        otherwise the words a knob string accepts: ``0/1/on/off/yes/no/True``
        for booleans, space- or comma-separated numbers for colours and
        lists, comma-separated names for channels, plain text for strings.

        Examples
        --------
        >>> Param.color("c", [0, 0, 0, 1]).parse("1 0.5 0")
        [1.0, 0.5, 0.0, 1.0]
        >>> Param.bool("b", False).parse("on")
        True
        >>> Param.channels("ch", ["rgba"]).parse('["depth", "normal"]')
        ['depth', 'normal']
        """
        t = self.type
        if t in ("str", "path", "choice"):
            return self.check(text, where)
        try:
            value: Any = loads_strict(text)
        except JSONLimitError as e:  # JSON a strict parser refuses (a repeated key, deep nesting, NaN, 1e400)
            raise ParamError(f"{where or self.name}: {e}") from None
        except ValueError:  # not JSON: a word, a list of words
            value = text
        if t == "bool":
            if isinstance(value, str) or (isinstance(value, int) and not isinstance(value, bool) and value in (0, 1)):
                b = bool_word(str(value))
                if b is not None:
                    value = b
        elif t in ("color", "floats") and isinstance(value, str):
            words = value.replace(",", " ").split()
            try:
                nums = [float(w) for w in words]
            except ValueError:
                nums = None
            if nums and not all(math.isfinite(x) for x in nums):
                raise ParamError(f"{where or self.name}: expected finite numbers, got {_fmt(text, 40)}")
            if nums:
                value = nums[0] if (t == "color" and len(nums) == 1) else nums
        elif t in ("int", "float") and isinstance(value, str):
            try:
                value = float(value) if t == "float" else int(value)
            except ValueError:
                pass
            else:
                if isinstance(value, float) and not math.isfinite(value):  # "inf", "nan", 1e999 as text
                    raise ParamError(f"{where or self.name}: expected a finite number, got {_fmt(text, 40)}")
        return self.check(value, where)

    def describe(self) -> dict[str, Any]:
        """A JSON-able description (for ``npr-comp nodes --json``)."""
        d: dict[str, Any] = {"name": self.name, "type": self.type, "default": self.default}
        if self.type in ("float", "int") and self.animatable:
            d["animatable"] = True  # {"keys": [[frame, value], ...], "interp": ...} or {"expr": "..."}
        if self.min is not None:
            d["min"] = self.min
        if self.max is not None:
            d["max"] = self.max
        if self.choices is not None:
            d["choices"] = list(self.choices)
        if self.unit:
            d["unit"] = self.unit
        if self.pixel_sized:
            d["pixel_sized"] = True if self.pixel_sized is True else "depends on params"
        if self.aliases:
            d["aliases"] = list(self.aliases)
        d["doc"] = self.doc
        return d


NeedsFn = Callable[[Mapping[str, Any]], Iterable[str]]
#: A node's cross-knob check: resolved params -> problems, each ``"knob: message"`` (or raises ParamError).
CheckFn = Callable[[Mapping[str, Any]], "Iterable[str] | None"]


def check_doc(fn: CheckFn) -> str:
    """What a cross-knob check requires, for ``npr-comp nodes``: its docstring's first line (else its name)."""
    doc = inspect.getdoc(fn) or ""
    return doc.split("\n\n")[0].replace("\n", " ").strip() or getattr(fn, "__name__", "check")


@dataclass(frozen=True)
class ParamGroup:
    """Knobs a node function receives together, as one frozen dataclass (the op's options object).

    The node still declares every knob as a flat :class:`Param` (the graph
    document, ``validate``, scripts and ``npr-comp nodes`` see those); the
    group names which of them make up an instance of ``cls``, built from the
    resolved (and pixel-scaled) values just before the node runs. The
    dataclass's ``__post_init__`` holds the group's cross-knob rules: it
    raises :class:`~npr_comp.errors.ParamError` with a message starting with
    the field it is about, and :meth:`NodeType.check_params` runs it when a
    graph is validated, so ``validate`` reports the rule with its JSON path
    and the op enforces the same rule for a library caller.

    Parameters
    ----------
    name : str
        The node function's keyword-only parameter that receives the instance.
    cls : type
        A frozen dataclass; each of its fields is filled from a knob.
    knobs : dict of str to str, optional
        Field -> knob name, for fields not named as their knob.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class Band:
    ...     lo: float = 0.0
    ...     hi: float = 1.0
    ...     def __post_init__(self):
    ...         if self.lo > self.hi:
    ...             raise ParamError(f"lo: {self.lo} must be at most hi ({self.hi})")
    >>> g = ParamGroup("band", Band, {"lo": "band_lo"})
    >>> g.fields()
    {'lo': 'band_lo', 'hi': 'hi'}
    >>> g.build({"band_lo": 0.2, "hi": 0.5, "other": 1})
    Band(lo=0.2, hi=0.5)
    >>> g.problems({"band_lo": 0.9, "hi": 0.5})
    ['band_lo: 0.9 must be at most hi (0.5)']
    """

    name: str
    cls: type
    knobs: Mapping[str, str] = field(default_factory=dict)

    def fields(self) -> dict[str, str]:
        """Field -> knob name, in the dataclass's field order."""
        import dataclasses

        return {f.name: self.knobs.get(f.name, f.name) for f in dataclasses.fields(self.cls) if f.init}

    def build(self, params: Mapping[str, Any]) -> Any:
        """The instance for resolved ``params`` (knob name -> value)."""
        return self.cls(**{f: params[k] for f, k in self.fields().items()})

    def describe(self) -> dict[str, Any]:
        """A JSON-able description (``npr-comp nodes --json``): name, class, knobs, the class's one-line doc."""
        doc = inspect.getdoc(self.cls) or ""
        return {"name": self.name, "class": f"{self.cls.__module__}.{self.cls.__qualname__}",
                "knobs": list(self.fields().values()), "doc": doc.split("\n\n")[0].replace("\n", " ")}

    def problems(self, params: Mapping[str, Any]) -> list[str]:
        """The group's rule violations for ``params``, each starting with its knob's name (empty: none)."""
        try:
            self.build(params)
        except ParamError as e:
            msg = str(e)
            for f, k in self.fields().items():
                if f != k and (msg == f or msg[len(f):len(f) + 1] in (":", " ", "/") and msg.startswith(f)):
                    msg = k + msg[len(f):]
                    break
            return [msg]
        return []


@dataclass(frozen=True)
class Input:
    """A node input.

    Parameters
    ----------
    name : str
        Input name (``"image"``, ``"aovs"``, ``"B"``, ``"A"``, ``"mask"``...).
        Inputs are also numbered in declaration order (input 0 is the main
        one, as in Nuke).
    needs : tuple of str or callable
        Roles or channels the node requires from this input; a callable of
        the resolved params may compute them (e.g. a Shuffle's sources).
        :data:`ALL` means every channel.
    optional_needs : tuple of str or callable
        Roles or channels used when present; a callable of the resolved params may compute them
        (e.g. a position pass read only for a knob that uses it).
    passthrough : bool
        The node's output carries this input's other channels through, so
        what downstream nodes need flows up through this input.
    required : bool
        Whether a connection is required.
    doc : str
        Description.
    """

    name: str
    needs: tuple[str, ...] | NeedsFn = ()
    optional_needs: tuple[str, ...] | NeedsFn = ()
    passthrough: bool = True
    required: bool = True
    doc: str = ""

    def needs_for(self, params: Mapping[str, Any]) -> tuple[set[str], set[str]]:
        """Required and optional needs for resolved params."""
        req = self.needs(params) if callable(self.needs) else self.needs
        opt = self.optional_needs(params) if callable(self.optional_needs) else self.optional_needs
        return set(req), set(opt)


@dataclass
class Context:
    """What a node function may know about its evaluation.

    Parameters
    ----------
    node : str
        The node's name.
    op : str
        The node's op.
    frame : int or None
        The frame being evaluated.
    base_dir : Path
        Folder that relative paths resolve against (the graph file's folder).
    channels : dict
        For source nodes: ``{"roles": set, "channels": set, "all": bool, "required": set, "camera": bool}``,
        what downstream nodes need (so a reader loads only that): ``required`` the roles some node cannot do
        without (a reader may derive those), ``camera`` whether some node uses the camera (:data:`CAMERA`).
    pixel_scale : float
        Frame height over the graph's reference height: the factor the
        evaluator applied to the node's pixel-sized knobs (1 for nodes with no
        image input). Nodes use it for pixel-sized quantities that are not
        knobs (e.g. a paper texture made at reference resolution).
    view : str or None
        The view (stereo eye) being evaluated; None in a mono run (a reader
        then reads the hero view).
    views : tuple of str
        Every view of the run, hero first (``()`` in a mono run).
    view_inputs : dict or None
        For a sink that gathers views: view -> its input image, every view of
        the run (None otherwise).
    keep : frozenset of str or None
        The roles and channel names the node's consumers read of its result
        (None: all of them, e.g. an output node). A node may skip making a
        channel no consumer reads (the Outline's coverage matte); the
        evaluator drops such channels anyway.
    donated : frozenset of str
        Input names whose images no one reads after this node, in this
        evaluation or a later one: the node may overwrite their planes in
        place (the Outline draws its lines into the beauty it was given)
        instead of copying them. Empty unless the evaluator releases results
        as it goes (batch runs); a node must give the same pixels either way.
    """

    node: str = ""
    op: str = ""
    frame: int | None = None
    base_dir: Path = field(default_factory=Path.cwd)
    channels: dict[str, Any] = field(default_factory=dict)
    pixel_scale: float = 1.0
    view: str | None = None
    views: tuple[str, ...] = ()
    view_inputs: Mapping[str, Any] | None = None
    keep: frozenset[str] | None = None
    donated: frozenset[str] = frozenset()
    _warned: set[str] = field(default_factory=set)

    def resolve_path(self, path: str) -> Path:
        """A path param resolved against :attr:`base_dir` (``~`` expanded)."""
        p = Path(path).expanduser()
        return p if p.is_absolute() else (self.base_dir / p)

    def warn_once(self, key: str, message: str) -> None:
        """Log a warning once per evaluator (e.g. a fallback that applies to every frame)."""
        k = f"{self.node}:{key}"
        with _WARN_LOCK:  # evaluators on threads of one run share the set
            if k in self._warned:
                return
            self._warned.add(k)
        log.warning("%s (%s): %s", self.node, self.op, message)


_WARN_LOCK = threading.Lock()

#: The words a boolean knob accepts as text (``--set``, knob strings of scripts), case-insensitive.
TRUE_WORDS = frozenset({"true", "1", "on", "yes"})
FALSE_WORDS = frozenset({"false", "0", "off", "no"})


def bool_word(text: str) -> bool | None:
    """True or False for a boolean word (:data:`TRUE_WORDS`, :data:`FALSE_WORDS`), None for another.

    Examples
    --------
    >>> bool_word("On"), bool_word("0"), bool_word("maybe")
    (True, False, None)
    """
    w = text.strip().lower()
    return True if w in TRUE_WORDS else False if w in FALSE_WORDS else None


@dataclass(frozen=True)
class NodeType:
    """A registered node type. Build it with :func:`node`."""

    name: str
    fn: Callable[..., Any]
    inputs: tuple[Input, ...]
    params: tuple[Param, ...]
    version: int = 1
    produces: tuple[str, ...] | Callable[[Mapping[str, Any]], Iterable[str]] = ()
    category: str = "misc"
    doc: str = ""
    uses_frame: bool | Callable[[Mapping[str, Any]], bool] = False
    sink: bool = False
    fingerprint: Callable[[Mapping[str, Any], Context], Any] | None = None
    module: str = ""
    checks: tuple[CheckFn, ...] = ()
    views: str | Callable[[Mapping[str, Any]], str] = "hero"
    source_views: Callable[[Mapping[str, Any], Context], Sequence[str]] | None = None
    threads: bool = True
    preflight: Callable[[Mapping[str, Any], Context], None] | None = None
    frames_on_disk: Callable[[Mapping[str, Any], Context], Sequence[int] | None] | None = None
    explain: Callable[[Mapping[str, Any], Context, Sequence[int | None]], list[str]] | None = None
    time_offset: Callable[[Mapping[str, Any]], int] | None = None
    plugin: str = ""
    groups: tuple[ParamGroup, ...] = ()
    files: str = ""

    @property
    def is_source(self) -> bool:
        return not self.inputs

    def view_mode(self, params: Mapping[str, Any]) -> str:
        """How a sink takes the views of a stereo run: ``each`` (called once per view), ``gather``
        (once, with every view: :attr:`Context.view_inputs`) or ``hero`` (once, for the hero view)."""
        mode = self.views(params) if callable(self.views) else self.views
        if mode not in VIEW_MODES:
            raise TypeError(f"node type {self.name}: views gave {mode!r}, expected one of {', '.join(VIEW_MODES)}")
        return mode

    def param(self, name: str) -> Param:
        """The knob ``name``, or the knob that has ``name`` among its aliases (its former names)."""
        for p in self.params:
            if p.name == name:
                return p
        for p in self.params:
            if name in p.aliases:
                return p
        raise KeyError(name)

    def input_index(self, name_or_index: str | int) -> int:
        if isinstance(name_or_index, int):
            if not 0 <= name_or_index < len(self.inputs):
                raise KeyError(name_or_index)
            return name_or_index
        for i, inp in enumerate(self.inputs):
            if inp.name == name_or_index:
                return i
        raise KeyError(name_or_index)

    def defaults(self) -> dict[str, Any]:
        return {p.name: p.default for p in self.params}

    def resolve_params(self, given: Mapping[str, Any], where: str = "") -> dict[str, Any]:
        """Defaults overlaid with ``given``, each checked.

        Raises
        ------
        ParamError
            For an unknown knob (listing the knobs), a bad value, or a
            cross-knob check that fails (:meth:`check_params`).
        """
        out = self.resolved_defaults()
        seen: dict[str, str] = {}
        for k, v in given.items():
            try:
                p = self.param(k)
            except KeyError:
                raise ParamError(self.unknown_param_message(k, where)) from None
            if p.name in seen:
                raise ParamError(f"{where}{k}: '{k}' and '{seen[p.name]}' are the same knob of {self.name} "
                                 f"('{p.name}'; the other is its former name): give one")
            seen[p.name] = k
            out[p.name] = p.check(v, f"{where}{k}" if where else f"{self.name}.{k}")
        problems = self.check_params(out, where)
        if problems:
            raise ParamError("; ".join(problems))
        return out

    def resolved_defaults(self) -> dict[str, Any]:
        """Every knob's default, checked and normalised (as :meth:`resolve_params` with nothing given)."""
        return {p.name: p.check(p.default, f"{self.name}.{p.name}") for p in self.params}

    def check_params(self, params: Mapping[str, Any], where: str = "",
                     connected: Iterable[str] | None = None) -> list[str]:
        """Problems the node's cross-knob checks find in resolved params (empty: none).

        Each check returns (or raises, as a :class:`ParamError`) messages that
        start with the knob they are about (``"edge_width: 0.2 must be ..."``);
        they are prefixed with ``where`` (``"nodes.spawn.params."``, default
        ``"<Op>."``), so each problem carries its JSON path. A check taking a
        second argument also gets the names of the connected inputs
        (``connected``; skipped when that is None).

        Examples
        --------
        >>> def lower_below(p):
        ...     return [] if p["lo"] < p["hi"] else [f"lo: {p['lo']} must be below hi ({p['hi']})"]
        >>> nt = NodeType("T", lambda ctx: None, (), (Param.float("lo", 0.0), Param.float("hi", 1.0)),
        ...               checks=(lower_below,))
        >>> nt.check_params({"lo": 2.0, "hi": 1.0}, "nodes.t.params.")
        ['nodes.t.params.lo: 2.0 must be below hi (1.0)']
        """
        prefix = where or f"{self.name}."
        out: list[str] = []
        if self.animated(params):  # the rules between knobs hold at every frame: checked there (params_at)
            return out
        for fn in self.checks:
            wants_inputs = len(inspect.signature(fn).parameters) > 1  # fn(params, connected input names)
            if wants_inputs and connected is None:
                continue  # a rule about connections: the graph runs it (Graph.problems), knowing them
            try:
                found = list((fn(params, set(connected or ())) if wants_inputs else fn(params)) or ())
            except ParamError as e:
                found = [str(e)]
            out += [f"{prefix}{m}" for m in found]
        for g in self.groups:  # the options objects' own rules (__post_init__)
            out += [f"{prefix}{m}" for m in g.problems(params) if f"{prefix}{m}" not in out]
        return out

    def animated(self, params: Mapping[str, Any]) -> bool:
        """Whether some numeric knob of ``params`` is animated (keys or an expression)."""
        return any(is_animated(params.get(p.name)) for p in self.params if p.type in ("float", "int"))

    def params_at(self, params: Mapping[str, Any], frame: int | None, where: str = "",
                  checked: bool = True) -> dict[str, Any]:
        """``params`` with each animated knob at its value at ``frame``, and the knobs' rules checked there.

        ``checked`` false: the values only, unchecked (what a plan reads from them, e.g. which
        AOVs a node needs, before any frame is known).

        Raises
        ------
        ParamError
            A value out of its knob's range at that frame, or a broken rule between knobs there.
        """
        if not self.animated(params):
            return dict(params)
        prefix = where or f"{self.name}."
        out = dict(params)
        for p in self.params:
            v = params.get(p.name)
            if p.type in ("float", "int") and is_animated(v):
                out[p.name] = (p.at_frame if checked else p.value_at)(v, frame, f"{prefix}{p.name}")
        if checked:
            bad = self.check_params(out, where)
            if bad:
                raise ParamError("; ".join(bad))
        return out

    def call(self, ctx: Context, *inputs: Any, **params: Any) -> Any:
        """Run the node function on its inputs and resolved knobs (flat; grouped ones built: :meth:`fn_kwargs`)."""
        return self.fn(ctx, *inputs, **self.fn_kwargs(params))

    def fn_kwargs(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """The node function's keyword arguments for resolved ``params``: flat knobs, grouped ones built.

        Examples
        --------
        >>> from dataclasses import dataclass
        >>> @dataclass(frozen=True)
        ... class Pair:
        ...     a: int = 0
        ...     b: int = 0
        >>> nt = NodeType("T", lambda ctx, *, pair, c: None, (),
        ...               (Param.int("a", 0), Param.int("b", 0), Param.int("c", 0)), groups=(ParamGroup("pair", Pair),))
        >>> nt.fn_kwargs({"a": 1, "b": 2, "c": 3})
        {'c': 3, 'pair': Pair(a=1, b=2)}
        """
        if not self.groups:
            return dict(params)
        grouped = {k for g in self.groups for k in g.fields().values()}
        kw = {k: v for k, v in params.items() if k not in grouped}
        for g in self.groups:
            kw[g.name] = g.build(params)
        return kw

    @property
    def pixel_params(self) -> tuple[str, ...]:
        """Names of the pixel-sized knobs (those scaled with the frame height)."""
        return tuple(p.name for p in self.params if p.pixel_sized)

    def scale_params(self, params: Mapping[str, Any], scale: float, absolute: Iterable[str] = (),
                     on_clamp: Callable[[str, float, float], None] | None = None) -> dict[str, Any]:
        """Resolved params with the pixel-sized knobs multiplied by ``scale``.

        Floats are multiplied, integers rounded; both are kept within the
        knob's declared range (a 1 px box stays at least 1 px; a stroke never
        gets shorter than its op allows), and ``on_clamp(name, wanted, used)``
        hears of every value that had to be. Knobs named in ``absolute`` keep
        their values (absolute pixels).

        Examples
        --------
        >>> nt = NodeType("T", lambda ctx: None, (), (Param.float("w", 2.0, pixel_sized=True),
        ...                                         Param.int("n", 3, min=1, pixel_sized=True), Param.float("t", 0.5)))
        >>> nt.scale_params({"w": 2.0, "n": 3, "t": 0.5}, 0.25)
        {'w': 0.5, 'n': 1, 't': 0.5}
        >>> nt.scale_params({"w": 2.0, "n": 3, "t": 0.5}, 4.0, absolute=["w"])
        {'w': 2.0, 'n': 12, 't': 0.5}
        """
        out = dict(params)
        if scale == 1.0:
            return out
        keep = set(absolute)
        for p in self.params:
            if not p.pixel_sized or p.name in keep or out.get(p.name) is None:
                continue
            if callable(p.pixel_sized) and not p.pixel_sized(params):
                continue
            wanted = out[p.name] * scale
            v = min(max(wanted, p.min if p.min is not None else -math.inf), p.max if p.max is not None else math.inf)
            if p.type == "int":
                v = int(min(max(round(v), math.ceil(p.min) if p.min is not None else 0),
                            math.floor(p.max) if p.max is not None else 2**62))
            if on_clamp is not None and abs(v - wanted) > (0.5 if p.type == "int" else 1e-9 * abs(wanted)):
                on_clamp(p.name, wanted, v)
            out[p.name] = v
        return out

    def unknown_param_message(self, k: str, where: str = "") -> str:
        names = [p.name for p in self.params]
        hint = did_you_mean(k, names)
        return f"{where}{path_part(k)}: unknown knob for {self.name}{hint}; knobs: {', '.join(names) or '(none)'}"

    def produces_for(self, params: Mapping[str, Any]) -> tuple[str, ...]:
        """Roles/channels the node writes, for resolved params (``produces`` may be a callable of them)."""
        p = self.produces
        return tuple(p(params)) if callable(p) else p

    def frame_dependent(self, params: Mapping[str, Any]) -> bool:
        u = self.uses_frame
        return bool(u(params)) if callable(u) else bool(u)

    def describe(self) -> dict[str, Any]:
        """A JSON-able description (for ``npr-comp nodes --json``)."""
        return {
            "op": self.name,
            "version": self.version,
            "category": self.category,
            "plugin": self.plugin,
            "module": self.module,
            "doc": self.doc,
            "inputs": [
                {
                    "name": i.name,
                    "index": n,
                    "required": i.required,
                    "needs": "(depends on params)" if callable(i.needs) else list(i.needs),
                    "optional_needs": "(depends on params)" if callable(i.optional_needs)
                    else list(i.optional_needs),
                    "doc": i.doc,
                }
                for n, i in enumerate(self.inputs)
            ],
            "params": [p.describe() for p in self.params],
            "checks": [check_doc(fn) for fn in self.checks],
            "groups": [g.describe() for g in self.groups],
            "produces": "(depends on params)" if callable(self.produces) else list(self.produces),
            "outputs": ["out"],
        }


_REGISTRY: dict[str, NodeType] = {}

#: How a sink takes the views of a stereo run (see :func:`node`).
VIEW_MODES = ("each", "gather", "hero")


def node(
    name: str,
    *,
    inputs: Sequence[Input] = (),
    params: Sequence[Param] = (),
    version: int = 1,
    produces: Sequence[str] | Callable[[Mapping[str, Any]], Iterable[str]] = (),
    category: str = "misc",
    uses_frame: bool | Callable[[Mapping[str, Any]], bool] = False,
    sink: bool = False,
    fingerprint: Callable[[Mapping[str, Any], Context], Any] | None = None,
    checks: Sequence[CheckFn] = (),
    views: str | Callable[[Mapping[str, Any]], str] = "hero",
    source_views: Callable[[Mapping[str, Any], Context], Sequence[str]] | None = None,
    threads: bool = True,
    preflight: Callable[[Mapping[str, Any], Context], None] | None = None,
    frames_on_disk: Callable[[Mapping[str, Any], Context], Sequence[int] | None] | None = None,
    groups: Sequence[ParamGroup] = (),
    files: str = "",
    explain: Callable[[Mapping[str, Any], Context, Sequence[int | None]], list[str]] | None = None,
    time_offset: Callable[[Mapping[str, Any]], int] | None = None,
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Register a node type; see the module docstring.

    The decorated function is returned unchanged.

    ``views`` says how a sink takes the views of a stereo run (a string or a
    function of the resolved params, see :data:`VIEW_MODES`): ``each``, called
    once per view (a file pattern with ``%V``); ``gather``, called once with
    every view's input in :attr:`Context.view_inputs` (a multi-view EXR);
    ``hero`` (the default), called for the hero view only (a PNG without
    ``%V``). A run is stereo when some sink it needs is not ``hero``; its
    views are those the sources offer: ``source_views(params, ctx)`` of a
    source node (a reader: the file's views, hero first) for the run's first frame.

    ``threads=False`` says the node cannot run in two threads of one process
    at once (the renderer: an OpenGL context belongs to one thread); a run of
    a graph holding one renders its frames one after the other in a process,
    instead of overlapping them on threads.

    ``preflight(params, ctx)`` of a source checks, from headers alone, what
    would make every frame fail (an AOV some node requires that the file
    lacks and cannot be derived), and raises that error; a run calls it for
    its first frame in the parent process before any frame starts or any
    worker is spawned. It ignores what concerns one frame only (a missing
    or damaged file: the frame loop reports or skips it).

    ``frames_on_disk(params, ctx)`` of a source gives the frames its sequence
    has on disk (sorted), or None when it is not a sequence: a run given no
    frames renders the range every such source covers.

    ``explain(params, ctx, frames)`` says in lines, from headers and the file system alone, what
    the node will do over ``frames`` (``npr-comp run --dry-run``): a reader the files, channels and
    parts it will read, a writer the files it will write and which exist.

    ``time_offset(params)`` of a node that shows its inputs at another frame (Nuke's TimeOffset)
    gives the shift in frames: evaluating the node at frame *f* evaluates its inputs at *f + shift*
    (:attr:`Plan.steps <npr_comp.evaluate.Plan>`); ``-j`` and a Dask cluster respect it, the
    cluster as task dependencies.

    ``files`` is ``"reads"`` for a node that reads the frames of its ``file``
    knob (a reader: ``npr-comp run --input``, ``--aov`` and ``--view`` go to
    it, and no writer may write over its files) and ``"writes"`` for one that
    writes them (``--output`` goes to it); the command line names no op.

    ``groups`` (:class:`ParamGroup`) pass some knobs to the function as
    one frozen dataclass each, under the group's name, instead of one keyword
    each; the dataclasses' rules run with the ``checks``.

    ``checks`` are cross-knob checks: functions of the resolved params that
    return problems (``"knob: message"``, e.g. a lower bound that must stay
    below a threshold). They run wherever params are checked, in
    ``validate`` (with the node's JSON path) as at render time, so a node
    never refuses at render time what validation accepted. The defaults must
    pass them. ``npr-comp nodes --json`` lists their docstrings.

    Raises
    ------
    TypeError
        At import, for any declaration mistake.
    """

    def deco(fn: Callable[..., Any]) -> Callable[..., Any]:
        _check_declaration(name, fn, inputs, params, groups)
        if files not in FILE_ROLES or (files and not any(p.name == "file" and p.type == "path" for p in params)):
            raise TypeError(f"{name}: files={files!r} must be one of {FILE_ROLES}, with a path knob 'file'")
        doc = inspect.getdoc(fn) or ""
        nt = NodeType(
            name=name,
            fn=fn,
            inputs=tuple(inputs),
            params=tuple(params),
            version=version,
            produces=produces if callable(produces) else tuple(produces),
            category=category,
            doc=doc.split("\n\n")[0].replace("\n", " "),
            uses_frame=uses_frame,
            sink=sink,
            fingerprint=fingerprint,
            module=fn.__module__,
            checks=tuple(checks),
            views=views,
            source_views=source_views,
            threads=threads,
            preflight=preflight,
            frames_on_disk=frames_on_disk,
            explain=explain,
            time_offset=time_offset,
            plugin=_plugin or fn.__module__,
            groups=tuple(groups),
            files=files,
        )
        bad = nt.check_params(nt.resolved_defaults())
        if bad:
            raise TypeError(f"{name}: the defaults fail the node's checks: {'; '.join(bad)}")
        old = _REGISTRY.get(name)
        if old is not None and (old.module, old.fn.__qualname__) != (nt.module, fn.__qualname__):
            raise TypeError(f"node type '{name}' is declared twice ({old.module} and {nt.module})")
        _REGISTRY[name] = nt
        return fn

    return deco


#: The values of :func:`node`'s ``files``: what a node does with the frames of its ``file`` knob.
FILE_ROLES = ("", "reads", "writes")


def _check_groups(name: str, params: Sequence[Param], groups: Sequence[ParamGroup]) -> set[str]:
    """The knobs the groups take (each declared, in one group only); TypeError on a mistake."""
    import dataclasses

    declared = {p.name for p in params}
    taken: dict[str, str] = {}
    for g in groups:
        if not (isinstance(g.cls, type) and dataclasses.is_dataclass(g.cls)
                and g.cls.__dataclass_params__.frozen):  # type: ignore[attr-defined]
            raise TypeError(f"{name}: param group '{g.name}' needs a frozen dataclass, got {g.cls!r}")
        unknown = set(g.knobs) - set(g.fields())
        if unknown:
            raise TypeError(f"{name}: param group '{g.name}' maps fields {sorted(unknown)} that {g.cls.__name__} lacks")
        for f, k in g.fields().items():
            if k not in declared:
                raise TypeError(f"{name}: param group '{g.name}' field '{f}' names no declared knob '{k}'")
            if k in taken:
                raise TypeError(f"{name}: knob '{k}' is in two param groups ('{taken[k]}', '{g.name}')")
            taken[k] = g.name
    return set(taken)


def _check_declaration(name: str, fn: Callable[..., Any], inputs: Sequence[Input], params: Sequence[Param],
                       groups: Sequence[ParamGroup] = ()) -> None:
    if not name or not name[0].isupper() or not name.isalnum():
        raise TypeError(f"node type name '{name}' must be CamelCase letters and digits")
    seen: set[str] = set()
    for x in [*(i.name for i in inputs), *(p.name for p in params)]:
        if x in seen:
            raise TypeError(f"{name}: duplicate input/param name '{x}'")
        seen.add(x)
    sig = inspect.signature(fn)
    plist = list(sig.parameters.values())
    if not plist or plist[0].name != "ctx":
        raise TypeError(f"{name}: the function's first parameter must be 'ctx'")
    positional = [p.name for p in plist[1:] if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    if positional != [i.name for i in inputs]:
        raise TypeError(f"{name}: positional parameters {positional} must match the inputs {[i.name for i in inputs]}")
    kwonly = {p.name for p in plist if p.kind == p.KEYWORD_ONLY}
    grouped = _check_groups(name, params, groups)
    declared = ({p.name for p in params} - grouped) | {g.name for g in groups}
    if kwonly != declared:
        raise TypeError(
            f"{name}: keyword-only parameters {sorted(kwonly)} must match the declared params {sorted(declared)}"
            + (" (grouped knobs come as their group)" if groups else "")
        )
    for p in params:
        if p.type not in _PARAM_TYPES:
            raise TypeError(f"{name}.{p.name}: unknown param type '{p.type}'")
        if p.type == "choice" and not p.choices:
            raise TypeError(f"{name}.{p.name}: a choice param needs choices")
        try:
            p.check(p.default, f"{name}.{p.name} default")
        except ParamError as e:
            raise TypeError(str(e)) from None


#: Entry-point group of node-type plugins (the built-in nodes are the ``builtin`` entry).
PLUGIN_GROUP = "npr_comp.nodes"
#: Environment variable: folders (``os.pathsep``-separated) whose ``*.py`` files and packages are
#: node-type plugins, loaded after the entry points, as Nuke's and Gaffer's plugin paths.
PLUGIN_PATH_ENV = "NPR_COMP_PLUGIN_PATH"
#: The built-in plugin, loaded by name when the package's entry points are not installed (a source
#: tree on ``sys.path``).
_BUILTIN = ("builtin", "npr_comp.nodes:load")
_plugin: str = ""  # the plugin being loaded: recorded on the node types it registers
#: Plugins that failed to load: (plugin, one-line reason).
PLUGIN_ERRORS: list[tuple[str, str]] = []


def _one_line(e: BaseException) -> str:
    text = one_line(e) or type(e).__name__
    return f"{type(e).__name__}: {text}" if not isinstance(e, (ImportError, TypeError)) else text


def _entry_points() -> list[tuple[str, str, Callable[[], Any]]]:
    """(name, value, load) of the installed ``npr_comp.nodes`` entry points, the built-in first."""
    from importlib.metadata import entry_points

    found = [(ep.name, ep.value, ep.load) for ep in entry_points(group=PLUGIN_GROUP)]
    if not any(value == _BUILTIN[1] for _, value, _ in found):
        found.append((_BUILTIN[0], _BUILTIN[1], lambda: _import_target(_BUILTIN[1])))
    return sorted(found, key=lambda x: (x[1] != _BUILTIN[1], x[0]))


def _import_target(value: str) -> Any:
    import importlib

    module, _, attr = value.partition(":")
    obj = importlib.import_module(module)
    for part in attr.split(".") if attr else ():
        obj = getattr(obj, part)
    return obj


def _path_plugins() -> list[tuple[str, Callable[[], Any]]]:
    """(path, load) of the ``*.py`` files and packages in the ``$NPR_COMP_PLUGIN_PATH`` folders."""
    import importlib.util

    out: list[tuple[str, Callable[[], Any]]] = []
    for folder in [f for f in os.environ.get(PLUGIN_PATH_ENV, "").split(os.pathsep) if f.strip()]:
        folder = os.path.abspath(os.path.expanduser(folder))
        if not os.path.isdir(folder):
            PLUGIN_ERRORS.append((folder, f"${PLUGIN_PATH_ENV}: no such folder"))
            log.warning("node plugin folder %s (from $%s): no such folder (skipped)", folder, PLUGIN_PATH_ENV)
            continue
        for name in sorted(os.listdir(folder)):
            path = os.path.join(folder, name)
            if name.startswith(("_", ".")):
                continue
            if name.endswith(".py"):
                target = path
            elif os.path.isfile(os.path.join(path, "__init__.py")):
                target = os.path.join(path, "__init__.py")
            else:
                continue
            mod = "npr_comp_plugin_" + "".join(c if c.isalnum() else "_" for c in os.path.splitext(name)[0])

            def load(target: str = target, mod: str = mod, path: str = path) -> Any:
                spec = importlib.util.spec_from_file_location(
                    mod, target, submodule_search_locations=[path] if os.path.isdir(path) else None)
                if spec is None or spec.loader is None:
                    raise ImportError(f"cannot import {target}")
                module = importlib.util.module_from_spec(spec)
                import sys

                sys.modules[mod] = module
                try:
                    spec.loader.exec_module(module)
                except BaseException:
                    sys.modules.pop(mod, None)
                    raise
                return module
            out.append((path, load))
    return out


def _load_plugin(label: str, load: Callable[[], Any]) -> None:
    """Load one plugin; a failure (an import error, a bad declaration) is recorded and logged in one
    line, and the node types it registered before failing are removed."""
    global _plugin
    before = set(_REGISTRY)
    _plugin = label
    try:
        obj = load()
        if callable(obj) and not isinstance(obj, type):
            obj()
    except Exception as e:  # a broken plugin never takes the others down
        for name in set(_REGISTRY) - before:
            del _REGISTRY[name]
        PLUGIN_ERRORS.append((label, _one_line(e)))
        log.warning("node plugin %s: cannot load: %s (skipped)", label, _one_line(e))
    finally:
        _plugin = ""


def _load_all() -> None:
    """Load the node-type plugins: the ``npr_comp.nodes`` entry points (the built-in nodes first),
    then the files and packages in ``$NPR_COMP_PLUGIN_PATH``."""
    for name, value, load in _entry_points():
        _load_plugin(name if value == _BUILTIN[1] else f"{name} ({value})", load)
    for path, load in _path_plugins():
        _load_plugin(path, load)


_loaded = False


def registry() -> dict[str, NodeType]:
    """All registered node types, by op name (loads :mod:`npr_comp.nodes` once)."""
    global _loaded
    if not _loaded:
        _load_all()
        _loaded = True
    return dict(sorted(_REGISTRY.items()))


def get(op: str) -> NodeType:
    """The node type of an op.

    Raises
    ------
    KeyError
        With a message suggesting close names.
    """
    reg = registry()
    try:
        return reg[op]
    except KeyError:
        raise KeyError(f"unknown op '{op}'{did_you_mean(op, reg)}") from None


def param_path_base(p: Path | str | None) -> Path:
    """The folder relative paths of a graph resolve against."""
    return Path(p).resolve().parent if p else Path.cwd()

"""The parameters a sweep can vary: their names, units, bounds and the commands that use them."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

#: Grid kinds (every value is a sample) and draw kinds (``draws`` seeded samples).
GRIDS = ("values", "linspace", "logspace")
DRAWS = ("normal", "uniform", "lognormal")


@dataclass(frozen=True)
class ParameterKind:
    """What a parameter name means.

    Attributes:
        size: 1 (a number) or 3 (a vector).
        unit: its unit, for the docs and the column names.
        lower: values must be above this (``None``: any real); ``inclusive``: or equal to it.
        commands: the commands that use it.
        floating: it needs ``base = "floating"`` (``False``: any base; ``None``: a fixed base).
        suffixes: the column suffixes of a vector's components.
    """

    size: int
    unit: str
    lower: float | None
    commands: tuple[str, ...]
    floating: bool | None = False
    inclusive: bool = False
    suffixes: tuple[str, ...] = ()


_MOTION = ("torques", "simulate", "verify")
#: The fixed parameter names (a link's are ``link.NAME.<LINK_PARAMETERS key>``).
PARAMETERS: dict[str, ParameterKind] = {
    "satellite.mass": ParameterKind(1, "kg", 0.0, _MOTION, floating=True),
    "satellite.com": ParameterKind(3, "m", None, _MOTION, floating=True, suffixes=("x", "y", "z")),
    "satellite.inertia": ParameterKind(3, "kg m^2", 0.0, _MOTION, floating=True, suffixes=("xx", "yy", "zz")),
    "payload": ParameterKind(1, "kg", 0.0, ("torques",), inclusive=True),
    "gravity": ParameterKind(3, "m/s^2", None, _MOTION, floating=None, suffixes=("x", "y", "z")),
    "speed": ParameterKind(1, "m/s", 0.0, ("torques", "plan")),
    "rate": ParameterKind(1, "Hz", 0.0, ("torques",)),
}
#: A link's parameters: its mass [kg] or a factor on it, its CoM [m] in the link frame, the diagonal of its
#: inertia [kg m^2] in its inertial frame (the products kept) or a factor on the whole tensor.
LINK_PARAMETERS: dict[str, ParameterKind] = {
    "mass": ParameterKind(1, "kg", 0.0, _MOTION, inclusive=True),
    "mass_scale": ParameterKind(1, "", 0.0, _MOTION),
    "com": ParameterKind(3, "m", None, _MOTION, suffixes=("x", "y", "z")),
    "inertia": ParameterKind(3, "kg m^2", 0.0, _MOTION, suffixes=("xx", "yy", "zz")),
    "inertia_scale": ParameterKind(1, "", 0.0, _MOTION),
}
_LINK_NAME = re.compile(r"^link\.(?P<link>.+)\.(?P<what>[a-z_]+)$")


def link_name(name: str) -> re.Match[str] | None:
    """``link.NAME.WHAT`` split into ``link`` and ``what`` (``None``: not a link parameter)."""
    return _LINK_NAME.match(name)


@dataclass(frozen=True)
class Parameter:
    """One swept parameter.

    Attributes:
        name: its name (``satellite.mass``, ``link.link2.inertia_scale``).
        kind: what it is.
        how: a grid kind (:data:`GRIDS`) or a draw kind (:data:`DRAWS`).
        args: the grid's values, or the draw's arguments (numbers or 3-vectors).
        seed: the draw's seed (``None`` for a grid).
        link: the link's name for a link parameter.
    """

    name: str
    kind: ParameterKind
    how: str
    args: tuple[Any, ...]
    seed: int | None = None
    link: str | None = None

    @property
    def is_draw(self) -> bool:
        """A seeded draw (not a grid)."""
        return self.how in DRAWS

    @property
    def columns(self) -> list[str]:
        """The table's columns of this parameter (a vector's components ``NAME_x``...)."""
        return [self.name] if self.kind.size == 1 else [f"{self.name}_{s}" for s in self.kind.suffixes]

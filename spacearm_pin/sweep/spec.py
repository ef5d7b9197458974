"""The sweep spec (TOML): the command, its options, the swept parameters and the outputs kept.

Example (``sweep.toml``)::

    command = "torques"             # torques, simulate, plan or verify
    draws = 200                     # samples of the random parameters (with any draw)
    outputs = ["peak_torque", "torque_margin", "miss", "base_rotation"]   # default: all of the command's

    [options]                       # the command's options, as on its command line without the dashes
    waypoints = "waypoints.csv"     # torques' WAYPOINTS.csv
    base = "floating"

    [parameters]
    "satellite.mass" = {logspace = [100, 1e5, 13]}          # a grid: 13 masses, log-spaced
    "payload" = {normal = [10, 2], seed = 1}                 # 200 seeded draws [kg]
    "link.link2.inertia_scale" = {uniform = [0.9, 1.1], seed = 2}

Every key is checked here, before any work: an unknown key, parameter or output, a draw without
a seed, a grid or range that makes a mass (or another positive quantity) zero or negative is a
:class:`SweepSpecError` naming the key (exit 2).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..exceptions import SpacearmError
from .parameters import DRAWS, GRIDS, LINK_PARAMETERS, PARAMETERS, Parameter, ParameterKind, link_name

__all__ = ["DRAWS", "GRIDS", "LINK_PARAMETERS", "PARAMETERS", "Parameter", "ParameterKind", "SweepSpec",
           "SweepSpecError", "read_spec"]  # fmt: skip

#: The commands a sweep can run.
COMMANDS = ("torques", "simulate", "plan", "verify")
#: Most samples of one sweep (grid points times draws): the samples are built in memory before any
#: work (10^7 took over 30 s and gigabytes), and 10^6 floating profiles are weeks on one core.
MAX_SAMPLES = 1_000_000
#: Most samples per task (``chunk``).
MAX_CHUNK = 100_000
#: A normal draw of a positive quantity must have its mean this many standard deviations above
#: zero (else it would often be redrawn: use ``lognormal``).
NORMAL_MARGIN_SIGMAS = 3.0
#: Options a sweep refuses: per-sample files and exit codes have no meaning in a sweep.
REFUSED_OPTIONS = ("out", "plot", "json", "report", "strict", "html")
#: An option's name as the spec gives it (the command line's without the dashes).
OPTION_NAME = re.compile(r"[a-z][a-z0-9]*(?:[_-][a-z0-9]+)*")


class SweepSpecError(SpacearmError):
    """A sweep spec that cannot be run.

    Attributes:
        path: the spec file.
        key: the offending key (``parameters."satellite.mass"``).
        reason: what is wrong and what was expected.
    """

    def __init__(self, path: str | Path, key: str, reason: str):
        self.path, self.key, self.reason = str(path), key, reason
        super().__init__(f"{self.path}: {key}: {reason}")


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep spec (see the module docstring).

    Attributes:
        path: the spec file.
        command: the command swept.
        options: its options, as given (name without dashes -> value).
        parameters: the swept parameters, in the file's order.
        draws: seeded samples of the draws (1 without draws).
        outputs: the outputs asked for (``None``: all of the command's).
        chunk: samples per task (``None``: chosen by the engine).
    """

    path: Path
    command: str
    options: dict[str, Any]
    parameters: tuple[Parameter, ...]
    draws: int = 1
    outputs: tuple[str, ...] | None = None
    chunk: int | None = None
    text: str = field(default="", repr=False)


def read_spec(path: str | Path) -> SweepSpec:
    """Read and check a sweep spec.

    Raises:
        SweepSpecError: a malformed file or any bad key (see the module docstring).
    """
    import tomllib

    from ..atomic import input_problem

    path = Path(path)
    problem = input_problem(path)
    if problem is not None:
        raise SweepSpecError(path, "file", problem)
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except (OSError, UnicodeDecodeError) as exc:
        raise SweepSpecError(path, "file", f"cannot be read ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepSpecError(path, "file", f"is not valid TOML ({exc})") from None
    known = {"command", "options", "parameters", "draws", "outputs", "chunk"}
    for key in data:
        if key not in known:
            raise SweepSpecError(path, key, f"unknown key; expected {', '.join(sorted(known))}")
    command = data.get("command")
    if command not in COMMANDS:
        raise SweepSpecError(path, "command", f"{command!r}: expected one of {', '.join(COMMANDS)}")
    options = data.get("options", {})
    if not isinstance(options, dict):
        raise SweepSpecError(path, "options", "expected a table of the command's options")
    for key in options:
        if not OPTION_NAME.fullmatch(key):
            raise SweepSpecError(path, f"options.{key!r}", "expected an option's name without its dashes (base_mass)")
        if "help".startswith(key):  # argparse takes --he for --help: it would print the help and exit
            raise SweepSpecError(path, f"options.{key}", f"a sweep runs {command}, it prints no help: leave it out "
                                 f"(spacearm {command} --help lists the options)")  # fmt: skip
        if key.replace("-", "_") in REFUSED_OPTIONS:
            raise SweepSpecError(
                path, f"options.{key}", "a sweep writes no per-sample files or exit codes: leave it out"
            )
    base = str(options.get("base", "fixed"))
    raw = data.get("parameters", {})
    if not isinstance(raw, dict):
        raise SweepSpecError(
            path, "parameters", "expected a table: name = {values = [...]} or {normal = [...], seed = S}"
        )
    parameters = tuple(_parameter(path, name, value, command, base) for name, value in raw.items())
    has_draws = any(p.is_draw for p in parameters)
    draws = data.get("draws", None)
    if has_draws:
        if draws is None:
            raise SweepSpecError(path, "draws", "missing: the number of seeded samples of the random parameters")
        if not isinstance(draws, int) or isinstance(draws, bool) or draws < 1:
            raise SweepSpecError(path, "draws", f"{draws!r}: expected a whole number >= 1")
    elif draws is not None:
        raise SweepSpecError(path, "draws", "no parameter is drawn (normal, uniform, lognormal): leave it out")
    count = math.prod(len(p.args) for p in parameters if not p.is_draw) * (draws or 1)
    if count > MAX_SAMPLES:
        raise SweepSpecError(path, "parameters", f"{count} samples, more than MAX_SAMPLES = {MAX_SAMPLES}")
    outputs = data.get("outputs")
    if outputs is not None:
        from .commands import OUTPUTS

        if not isinstance(outputs, list) or not outputs or not all(isinstance(o, str) for o in outputs):
            raise SweepSpecError(path, "outputs", "expected a list of output names")
        for name in outputs:
            if name not in OUTPUTS[command]:
                raise SweepSpecError(
                    path, "outputs", f"{name!r} is not an output of {command}; expected some of "
                    f"{', '.join(OUTPUTS[command])}",
                )  # fmt: skip
        outputs = tuple(dict.fromkeys(outputs))
    chunk = data.get("chunk")
    if chunk is not None and (not isinstance(chunk, int) or isinstance(chunk, bool) or not 1 <= chunk <= MAX_CHUNK):
        raise SweepSpecError(path, "chunk", f"{chunk!r}: expected a whole number of samples per task, 1 to {MAX_CHUNK}")
    return SweepSpec(path, command, dict(options), parameters, draws or 1, outputs, chunk, text)


def _parameter(path: Path, name: str, value: Any, command: str, base: str) -> Parameter:
    """One ``parameters`` entry, checked (its kind, its use by the command, its values or draw)."""
    key = f'parameters."{name}"'
    link = None
    kind = PARAMETERS.get(name)
    match = link_name(name)
    if kind is None and match is not None:
        link = match["link"]
        kind = LINK_PARAMETERS.get(match["what"])
        if kind is None:
            raise SweepSpecError(path, key, f"unknown link parameter {match['what']!r}; expected "
                                 f"{', '.join(LINK_PARAMETERS)}")  # fmt: skip
    if kind is None:
        raise SweepSpecError(
            path, key, f"unknown parameter; expected one of {', '.join(PARAMETERS)} or link.NAME.(" +
            "|".join(LINK_PARAMETERS) + ")",
        )  # fmt: skip
    if command not in kind.commands:
        raise SweepSpecError(path, key, f"not used by {command} (only by {', '.join(kind.commands)})")
    if kind.floating and base != "floating":
        raise SweepSpecError(path, key, 'describes a free satellite: add base = "floating" to [options]')
    if kind.floating is None and base == "floating":
        raise SweepSpecError(path, key, "the free satellite is in orbit (zero gravity): leave gravity out")
    if not isinstance(value, dict):
        raise SweepSpecError(path, key, "expected a table such as {values = [...]} or {normal = [MEAN, STD], seed = S}")
    hows = [k for k in value if k in GRIDS + DRAWS]
    extra = [k for k in value if k not in GRIDS + DRAWS + ("seed",)]
    if extra:
        raise SweepSpecError(
            path, f"{key}.{extra[0]}", f"unknown key; expected one of {', '.join(GRIDS + DRAWS)}, seed"
        )
    if len(hows) != 1:
        raise SweepSpecError(path, key, f"expected exactly one of {', '.join(GRIDS + DRAWS)}, got {len(hows)}")
    how = hows[0]
    where = f"{key}.{how}"
    args = value[how]
    seed = value.get("seed")
    if how in GRIDS:
        if seed is not None:
            raise SweepSpecError(path, f"{key}.seed", f"{how} is a grid, not a draw: leave the seed out")
        values = _grid(path, where, how, args, kind)
        for v in values:
            _check_bound(path, where, v, kind)
        return Parameter(name, kind, how, tuple(values), None, link)
    if seed is None:
        raise SweepSpecError(path, key, f"{how} draws need a seed (seed = 0, 1, ...): the sweep must be reproducible")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise SweepSpecError(path, f"{key}.seed", f"{seed!r}: expected a whole number >= 0")
    if not isinstance(args, list) or len(args) != 2:
        raise SweepSpecError(path, where, f"expected [{'LOW, HIGH' if how == 'uniform' else 'CENTRE, SPREAD'}]")
    a, b = (_number_or_vector(path, where, x, kind.size) for x in args)
    if how == "uniform":
        if any(lo > hi for lo, hi in zip(_items(a), _items(b), strict=True)):
            raise SweepSpecError(path, where, "expected LOW <= HIGH")
        _check_bound(path, where, a, kind)
    else:
        if any(s < 0 for s in _items(b)):
            raise SweepSpecError(path, where, "the spread (standard deviation, sigma) must be >= 0")
        if how == "lognormal":
            if kind.lower is None or kind.lower != 0.0:
                raise SweepSpecError(path, where, f"lognormal draws are positive; {name} may be negative: use normal")
            if any(m <= 0 for m in _items(a)):
                raise SweepSpecError(path, where, "the median of a lognormal draw must be > 0")
        elif kind.lower is not None:
            for m, s in zip(_items(a), _items(b), strict=True):
                if m - NORMAL_MARGIN_SIGMAS * s <= kind.lower:
                    raise SweepSpecError(
                        path, where, f"mean {m:g} is within {NORMAL_MARGIN_SIGMAS:g} standard deviations ({s:g}) of "
                        f"{kind.lower:g}: the draws would make it {'negative' if kind.lower == 0 else 'too small'}; "
                        "use lognormal, or a smaller spread",
                    )  # fmt: skip
    return Parameter(name, kind, how, (a, b), seed, link)


def _items(value: Any) -> list[float]:
    return list(value) if isinstance(value, tuple) else [value]


def _number_or_vector(path: Path, where: str, x: Any, size: int) -> Any:
    """A finite number (size 1) or a 3-vector as a tuple; a scalar spread of a vector is broadcast."""

    def finite(v: Any) -> float:
        try:  # a TOML integer beyond a float's range (10**400) overflows: not a finite number either
            number = float(v) if isinstance(v, int | float) and not isinstance(v, bool) else math.nan
        except OverflowError:
            number = math.nan
        if not math.isfinite(number):
            shown = repr(v) if len(repr(v)) <= 40 else f"{repr(v)[:20]}...({len(repr(v))} characters)"
            raise SweepSpecError(path, where, f"{shown}: expected a finite number")
        return number

    if size == 1:
        return finite(x)
    if isinstance(x, list):
        if len(x) != size:
            raise SweepSpecError(path, where, f"{x!r}: expected {size} numbers")
        return tuple(finite(v) for v in x)
    return (finite(x),) * size


def _grid(path: Path, where: str, how: str, args: Any, kind: ParameterKind) -> list[Any]:
    """The values of a grid (``values``; ``linspace``/``logspace`` = [FIRST, LAST, COUNT])."""
    import numpy as np

    if how == "values":
        if not isinstance(args, list) or not args:
            raise SweepSpecError(path, where, "expected a non-empty list of values")
        return [_number_or_vector(path, where, v, kind.size) for v in args]
    if not isinstance(args, list) or len(args) != 3:
        raise SweepSpecError(path, where, "expected [FIRST, LAST, COUNT]")
    count = args[2]
    if not isinstance(count, int) or isinstance(count, bool) or not 1 <= count <= MAX_SAMPLES:
        shown = repr(count) if len(repr(count)) <= 40 else f"{repr(count)[:20]}...({len(repr(count))} characters)"
        raise SweepSpecError(path, where, f"COUNT {shown}: expected a whole number from 1 to {MAX_SAMPLES}")
    first, last = (np.asarray(_number_or_vector(path, where, v, kind.size), float) for v in args[:2])
    if how == "logspace":
        if np.any(first <= 0) or np.any(last <= 0):
            raise SweepSpecError(path, where, "logspace's FIRST and LAST are values (numpy.geomspace): expected > 0")
        with np.errstate(all="ignore"):
            grid = np.geomspace(first, last, count)
    else:
        with np.errstate(all="ignore"):  # FIRST and LAST near the float range: LAST - FIRST overflows
            grid = np.linspace(first, last, count)
    if not np.all(np.isfinite(grid)):
        raise SweepSpecError(path, where, "FIRST and LAST are beyond the float range's arithmetic: expected "
                             "numbers within +-1e300")  # fmt: skip
    return [float(g) if kind.size == 1 else tuple(float(x) for x in g) for g in grid]


def _check_bound(path: Path, where: str, value: Any, kind: ParameterKind) -> None:
    if kind.lower is None:
        return
    for v in _items(value):
        if v < kind.lower or (v == kind.lower and not kind.inclusive):
            relation = ">=" if kind.inclusive else ">"
            noun = "mass" if kind.unit == "kg" else "value"
            raise SweepSpecError(path, where, f"{v:g} would make the {noun} {'negative' if v < 0 else 'zero'}: "
                                 f"expected {relation} {kind.lower:g}")  # fmt: skip

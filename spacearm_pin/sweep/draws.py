"""The samples of a sweep: the grids' product times the seeded draws, each physically consistent.

Sample ``i = g * draws + k`` is grid point ``g`` (the grids' Cartesian product, the first
parameter varying slowest) with draw ``k``: every grid point gets the same ``draws`` draws
(common random numbers, so that grid points compare on the same dispersion). Each drawn
parameter has its own generator (``numpy.random.default_rng(seed)``) and draws its ``k``-th
value in order, on the machine that starts the sweep: the samples are the same whatever the
worker count. A drawn value that is not physical (a mass <= 0, an inertia that breaks the
triangle inequality) is redrawn from the same generator, at most :data:`MAX_REDRAWS` times,
then refused: it is never used.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import numpy as np

from .spec import Parameter, SweepSpec, SweepSpecError

#: Draws of one value before a parameter is refused as (almost) never physical.
MAX_REDRAWS = 1000
#: Relative tolerance of the triangle inequality (rounding of a consistent tensor).
TRIANGLE_RTOL = 1e-12

#: ``check(parameter, value) -> reason or None``: why a drawn value is not physical.
Consistency = Callable[[Parameter, Any], "str | None"]


def triangle_problem(moments: np.ndarray) -> str | None:
    """Why principal moments [kg m^2] are not a rigid body's (``None``: they are).

    Args:
        moments: principal moments of inertia about the CoM, shape (3,).
    """
    m = np.sort(np.asarray(moments, float))
    if not np.all(np.isfinite(m)) or m[0] <= 0.0:
        return f"principal moments {np.round(m, 9).tolist()} are not all > 0"
    if m[0] + m[1] < m[2] * (1.0 - TRIANGLE_RTOL):
        shown = np.round(m, 9).tolist()
        return f"principal moments {shown} break the triangle inequality ({m[0]:.6g} + {m[1]:.6g} < {m[2]:.6g})"
    return None


def _draw(parameter: Parameter, rng: np.random.Generator) -> Any:
    a, b = (np.asarray(x, float) for x in parameter.args)
    size = parameter.kind.size
    with np.errstate(all="ignore"):  # a huge spread overflows to inf: refused by _physical, redrawn
        if parameter.how == "normal":
            x = rng.normal(a, b, size)
        elif parameter.how == "uniform":
            x = rng.uniform(a, b, size)
        else:  # lognormal: median a, sigma b of the logarithm
            x = np.exp(rng.normal(np.log(a), b, size))
    return float(x[0]) if size == 1 else tuple(float(v) for v in x)


def _physical(parameter: Parameter, value: Any, check: Consistency | None) -> str | None:
    kind = parameter.kind
    values = [value] if kind.size == 1 else list(value)
    if not all(np.isfinite(values)):
        return f"a drawn value {values} is not finite"
    if kind.lower is not None and any(v < kind.lower or (v == kind.lower and not kind.inclusive) for v in values):
        return f"a drawn value {values} is not > {kind.lower:g}"
    if parameter.name == "satellite.inertia":
        return triangle_problem(np.asarray(value))
    return None if check is None else check(parameter, value)


def sample_values(spec: SweepSpec, check: Consistency | None = None) -> list[dict[str, float]]:
    """The samples, in order: for each, the table's parameter columns -> value.

    Args:
        spec: the checked spec.
        check: a further consistency check (a link's inertia with its products, see
            :func:`~spacearm_pin.sweep.links.inertia_problem`), applied to grids and draws.

    Raises:
        SweepSpecError: a grid value that is not physical, or a draw redrawn :data:`MAX_REDRAWS`
            times without a physical value (naming the parameter, the sample and the seed).
    """
    grids = [p for p in spec.parameters if not p.is_draw]
    drawn = [p for p in spec.parameters if p.is_draw]
    for p in grids:
        for v in p.args:
            reason = _physical(p, v, check)
            if reason is not None:
                raise SweepSpecError(spec.path, f'parameters."{p.name}".{p.how}', reason)
    columns_of = {p.name: p.columns for p in spec.parameters}
    draws: list[list[Any]] = []
    for p in drawn:
        rng = np.random.default_rng(p.seed)
        values = []
        for k in range(spec.draws):
            for _ in range(MAX_REDRAWS):
                value = _draw(p, rng)
                reason = _physical(p, value, check)
                if reason is None:
                    break
            else:
                raise SweepSpecError(
                    spec.path, f'parameters."{p.name}"', f"draw {k} (seed {p.seed}) not physical after "
                    f"{MAX_REDRAWS} tries, last: {reason}; narrow the spread or move its centre",
                )  # fmt: skip
            values.append(value)
        draws.append(values)
    samples = []
    for point in itertools.product(*(p.args for p in grids)):
        for k in range(spec.draws):
            row: dict[str, float] = {}
            chosen = dict(zip((p.name for p in grids), point, strict=True))
            chosen.update({p.name: values[k] for p, values in zip(drawn, draws, strict=True)})
            for p in spec.parameters:  # the file's order
                value = chosen[p.name]
                row.update(zip(columns_of[p.name], [value] if p.kind.size == 1 else value, strict=True))
            samples.append(row)
    return samples


def parameter_value(parameter: Parameter, sample: dict[str, float]) -> Any:
    """A parameter's value in a sample: a number, or a 3-tuple for a vector."""
    if parameter.kind.size == 1:
        return sample[parameter.name]
    return tuple(sample[c] for c in parameter.columns)

"""Progress on stderr while a long command works: the stage it is in, a bar where there is a count.

Only on a terminal, and never with ``--json``: a command turns it on once with
:func:`configure` (``configure(not args.json)``), and any layer below reports through
:func:`stage` and :func:`bar`, which cost nothing when progress is off (the default, so a
library call, a test or a worker process prints nothing). The bar is ``tqdm``'s (samples
done, rate, time left).

Example::

    from spacearm_pin import progress

    progress.stage("simulating the six sec. 2.1 runs")
    with progress.bar(total=len(samples), desc="sweep", unit="sample") as advance:
        for sample in samples:
            ...
            advance(1)
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

__all__ = ["bar", "configure", "enabled", "stage"]

_state = {"enabled": False, "prefix": "spacearm"}
#: Widest bar [characters], and its width where the terminal does not say.
BAR_WIDTH = 100


def configure(wanted: bool, prefix: str = "spacearm") -> bool:
    """Turn progress on (when ``wanted`` and stderr is a terminal) or off.

    Args:
        wanted: the command wants progress (``not args.json``).
        prefix: what each stage line starts with (``"spacearm reproduce"``).

    Returns:
        Whether progress is now on.
    """
    isatty = getattr(sys.stderr, "isatty", None)
    _state["enabled"] = bool(wanted and isatty is not None and isatty())
    _state["prefix"] = prefix
    return bool(_state["enabled"])


def enabled() -> bool:
    """Whether progress is shown (see :func:`configure`)."""
    return bool(_state["enabled"])


def stage(text: str) -> None:
    """Say on stderr which stage the command is in (one line; nothing when progress is off)."""
    if _state["enabled"]:
        print(f"{_state['prefix']}: {text}", file=sys.stderr, flush=True)


@contextmanager
def bar(total: int, desc: str, unit: str = "it") -> Iterator[Callable[[int], None]]:
    """A progress bar of ``total`` steps on stderr; yields ``advance(n)``.

    Args:
        total: number of steps (samples, states, rows).
        desc: what is counted, shown before the bar.
        unit: the unit of a step, shown with the rate.

    Yields:
        ``advance(n)``, to call with the number of steps just done (a no-op when progress is off).
    """
    if not _state["enabled"]:
        yield lambda n: None
        return
    import shutil

    from tqdm import tqdm

    # a fixed width: tqdm's dynamic_ncols draws nothing on a terminal that reports 0 columns (a new pty)
    width = min(shutil.get_terminal_size((BAR_WIDTH, 24)).columns or BAR_WIDTH, BAR_WIDTH)
    with tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False, ncols=width) as handle:
        yield handle.update

"""A spec whose options fail every sample alike: found on its first samples, before the workers start.

A sample that fails is a row with its error, and the sweep goes on: one draw out of range must
not cost the other samples. But an option every sample's command refuses (a frame the robot
lacks, an unreachable waypoint file, a ``simulate`` start outside a joint's range) would fill
the whole table with the same error, after the whole cluster's work. So, before the workers
start, :func:`run_first_samples` computes in this process sample 0 and, when it fails with an
input error (a :class:`~spacearm_pin.exceptions.SpacearmError` the normal command exits 2 for,
not a failed computation), the *probe*: the first sample whose parameters all differ from
sample 0's (:func:`probe_index`). When the probe fails with the same error, word for word, the
error did not follow any swept value: it is the spec's, and the sweep is refused
(:class:`EverySampleFailsError`). A value-dependent failure names the value, or does not hit
the probe, and stays an error row. The rows computed here are real samples of the sweep and
are kept as parts: the check costs the serial run of one sample (two when the first fails).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .spec import SweepSpecError


class EverySampleFailsError(SweepSpecError):
    """Sample 0 and the probe, whose parameters all differ, fail with the same input error: the spec's options.

    Attributes:
        probe: the probe's sample number (0 when no parameter varies: every sample is sample 0).
        error: the samples' error (``Type: message``).
    """

    def __init__(self, path: str | Path, probe: int, error: str):
        self.probe, self.error = probe, error
        which = (f"samples 0 and {probe}, whose swept parameters all differ, both fail with it" if probe else
                 "the samples' parameters do not vary and sample 0 fails with it")  # fmt: skip
        super().__init__(path, "options", f"every sample fails the same way ({which}): {error}; fix the options "
                         "(nothing was written)")  # fmt: skip


def probe_index(samples: Sequence[dict[str, Any]]) -> int:
    """The first sample whose every varying parameter column differs from sample 0's (0: none varies).

    A column that has the same value in every sample is a constant, not a swept value, and is
    not asked to differ. Such a sample always exists: grids are a Cartesian product and every
    grid point gets the same draws, so a grid point differing in every grid column with a draw
    other than draw 0 is one.
    """
    if not samples:
        return 0
    first = samples[0]
    varying = [c for c in first if any(s[c] != first[c] for s in samples)]
    if not varying:
        return 0
    return next(i for i, s in enumerate(samples) if all(s[c] != first[c] for c in varying))


def is_input_error(exc: BaseException | None) -> bool:
    """True for an error the normal command reports as bad input (exit 2), not a failed computation (exit 3)."""
    from ..exceptions import SpacearmError

    return isinstance(exc, SpacearmError) and exc.exit_code == 2


def run_first_samples(job: Any, samples: Sequence[dict[str, Any]], done: set[int], path: str | Path) -> list[dict]:
    """Compute sample 0 (and the probe when it fails with an input error) here; their rows (see the module).

    Args:
        job: the :class:`~spacearm_pin.sweep.commands.SweepJob`.
        samples: every sample's parameters, in order.
        done: the samples a resumed sweep already holds: with sample 0 or the probe among them
            the check was made by the run that computed them, and nothing is computed here.
        path: the spec file (named in the error).

    Returns:
        The rows computed, in sample order, to be written as parts.

    Raises:
        EverySampleFailsError: the probe fails with sample 0's input error.
    """
    from .commands import sample_row

    probe = probe_index(samples)
    if not samples or 0 in done or probe in done:
        return []
    row, failure = sample_row(job, 0, samples[0])
    if not is_input_error(failure):
        return [row]
    if probe == 0:
        raise EverySampleFailsError(path, 0, str(row["error"]))
    probe_row, probe_failure = sample_row(job, probe, samples[probe])
    if is_input_error(probe_failure) and probe_row["error"] == row["error"]:
        raise EverySampleFailsError(path, probe, str(row["error"]))
    return [row, probe_row]

"""The CPU time of each part of ``spacearm reproduce``, run one after the other in this process.

Usage: ``python tools/reproduce_parts.py [DIR]`` (default: a temporary folder, removed). The parts
(:func:`spacearm_pin.reproduce.run.run_claims`) are what the workers run, longest first; the
work this process does meanwhile and the figures drawn at the end are listed too. CPU time
(``time.process_time``): on a loaded machine it says what a part costs, wall time what the other
processes left. Prints the parts longest first, their sum, and the whole run's CPU and wall time.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path


def main() -> None:
    """Run the reproduction with every part timed."""
    import spacearm_pin.reproduce.parallel as parallel

    times: list[tuple[float, str]] = []

    def run_tasks(tasks, jobs=None, meanwhile=None, then=None):
        out = []
        for what, function in ([meanwhile] if meanwhile is not None else []) + list(tasks):
            start = time.process_time()
            out.append(function())
            times.append((time.process_time() - start, what))
        out = out[1:] if meanwhile is not None else out
        if then is not None:  # the claims built after the parts, and their figures
            start = time.process_time()
            then[1](dict(enumerate(out)))
            times.append((time.process_time() - start, "the claims after the parts, their figures"))
        return out

    parallel.run_tasks = run_tasks
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()) / "rep"
    cpu, wall = time.process_time(), time.perf_counter()
    from spacearm_pin.reproduce.output import reproduce

    reproduce(folder, jobs=1)
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    for seconds, what in sorted(times, reverse=True):
        print(f"{seconds:6.2f} s  {what}")
    print(f"parts {sum(t for t, _ in times):.2f} s of CPU; the whole run {cpu:.2f} s of CPU, {wall:.2f} s wall")


if __name__ == "__main__":
    main()

"""The CSV formatting of a profile's table, the two ways, each timed in fresh processes.

Usage: ``python tools/csv_formatting.py [--repeat 7]``. A table of 60 001 rows and 18 columns is
serialised by orjson (a) as a 2-D list whose ``],[`` become line ends (``bytes.replace``) and (b) as
one flat list whose every 18th comma becomes a line end in place (what
:mod:`spacearm_pin.csv_table` does), then written; each in a new Python process (the page
faults of its first large allocations included), best of ``--repeat``. Checks that both files are
the same bytes.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

SETUP = """
import sys, time, numpy as np, orjson
gen = np.random.default_rng(0)
table = gen.uniform(-1, 1, size=(60001, 18)) * 10.0 ** gen.integers(-6, 3, size=(60001, 18))
start = time.perf_counter()
"""
WAYS = {
    "bytes.replace on the 2-D list": SETUP + """
text = orjson.dumps(table, option=orjson.OPT_SERIALIZE_NUMPY).replace(b"],[", b"\\n")
with open(sys.argv[1], "wb") as out:
    out.write(memoryview(text)[2:-2])
print(time.perf_counter() - start)
""",
    "every 18th comma of the flat list": SETUP + """
text = bytearray(orjson.dumps(table.reshape(-1), option=orjson.OPT_SERIALIZE_NUMPY))
chars = np.frombuffer(text, dtype=np.uint8)
chars[np.flatnonzero(chars == 44)[17::18]] = 10
with open(sys.argv[1], "wb") as out:
    out.write(memoryview(text)[1:-1])
print(time.perf_counter() - start)
""",
}


def main() -> None:
    """Time both ways and print one line each."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    folder = Path(tempfile.mkdtemp())
    written = []
    for i, (what, script) in enumerate(WAYS.items()):
        target = folder / f"{i}.csv"
        times = [
            float(subprocess.run([sys.executable, "-c", script, str(target)], capture_output=True, text=True,
                                 env=env, check=True).stdout)
            for _ in range(args.repeat)
        ]  # fmt: skip
        written.append(target.read_bytes())
        print(f"{what}: {1e3 * min(times):.1f} ms (best of {args.repeat} fresh processes)")
    print("same bytes" if written[0] == written[1] else "DIFFERENT BYTES")
    for path in folder.iterdir():
        path.unlink()
    folder.rmdir()


if __name__ == "__main__":
    main()

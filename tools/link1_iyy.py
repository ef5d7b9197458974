"""What link 1's impossible Iyy (table 2: 0.7654 kg m^2 > Ixx + Izz = 0.264) changes in a motion.

Runs the same commands on the arm's URDF and on a copy whose link 1 has a consistent
Iyy = 0.132 kg m^2 (Ixx = Izz), and prints the largest differences: with the base fixed link 1
only turns about the vertical axis and nothing changes; with the base floating the satellite's
pitch turns link 1 about its y axis, so Iyy enters.

Usage: ``python tools/link1_iyy.py`` (six commands, 10-25 s).
"""

from __future__ import annotations

import csv
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PRINTED, CONSISTENT = 'iyy="0.7654"', 'iyy="0.132"'
WAYPOINTS = "x,y,z\n2.5,0.0,0.3\n2.0,0.8,0.6\n2.2,-0.5,1.0\n"
RUNS = {
    "simulate --torque 0,2,0 (5 s), fixed base": ["simulate", "--torque", "0,2,0"],
    "simulate --torque 0,2,0 (5 s), floating base": ["simulate", "--torque", "0,2,0", "--base", "floating"],
    "torques w.csv, floating base": ["torques", "w.csv", "--base", "floating"],
}


def _rows(path: Path) -> list[dict[str, float]]:
    with path.open() as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def _attitude(rows: list[dict[str, float]]) -> np.ndarray:
    return np.array([[r["base_qx"], r["base_qy"], r["base_qz"], r["base_qw"]] for r in rows])


def main() -> None:
    """Run each command on both URDFs and print the largest differences."""
    urdf = (ROOT / "urdf" / "spacearm.urdf").read_text()
    assert urdf.count(PRINTED) == 1
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        (work / "consistent.urdf").write_text(urdf.replace(PRINTED, CONSISTENT))
        (work / "w.csv").write_text(WAYPOINTS)
        for label, argv in RUNS.items():
            out = {}
            for name, path in (("printed", ROOT / "urdf" / "spacearm.urdf"), ("consistent", work / "consistent.urdf")):
                target = work / f"{name}.csv"
                command = [sys.executable, "-m", "spacearm_pin", *argv, "--urdf", str(path), "--out", str(target)]
                subprocess.run(command, cwd=work, check=True, capture_output=True)
                out[name] = _rows(target)
            a, b = out["printed"], out["consistent"]
            joints = max(abs(r[k] - s[k]) for r, s in zip(a, b, strict=True) for k in ("q1", "q2", "q3"))
            line = f"{label}: joints differ by up to {joints:.2g} rad"
            if "base_qw" in a[0]:
                dot = np.abs(np.sum(_attitude(a) * _attitude(b), axis=1)).clip(max=1.0)
                line += f", the satellite's attitude by {np.max(2 * np.arccos(dot)):.2g} rad"
            if "tau2" in a[0] and argv[0] == "torques":
                for k in ("tau1", "tau2", "tau3"):
                    diff = max(abs(r[k] - s[k]) for r, s in zip(a, b, strict=True))
                    peak = max(abs(r[k]) for r in a)
                    line += f"; {k} by {diff:.2g} N m ({diff / peak:.2g} of its peak {peak:.3g} N m)"
            print(line)


if __name__ == "__main__":
    main()

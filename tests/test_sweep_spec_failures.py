"""A sweep whose options fail every sample alike is refused before the workers start; a draw's failure is a row.

The rule (:mod:`spacearm_pin.sweep.first_samples`): sample 0 runs in this process first; when it
fails with an input error (exit 2 of the normal command), so does the *probe*, the first sample
whose every varying parameter differs from sample 0's; the same error, word for word, is the
spec's and the sweep is refused in one line (exit 2, nothing written). The expected errors below
are those the normal command prints for the same options (run through :func:`spacearm_pin.cli.main`).
"""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from spacearm_pin.cli import main
from spacearm_pin.cli import sweep as cli_sweep
from spacearm_pin.sweep.engine import InProcess
from spacearm_pin.sweep.first_samples import probe_index

from .hostile import assert_unchanged, snapshot
from .refusals import refused

WAYPOINTS = "x,y,z\n2.0,0.5,1.0\n1.8,-0.4,1.2\n2.2,0.3,0.6\n"
#: A waypoint 17 m beyond the arm's reach: every sample's IK refuses it.
FAR = "x,y,z\n20.0,0.5,1.0\n1.8,-0.4,1.2\n"


class Recording(InProcess):
    """The in-process executor, recording whether the sweep started it (the workers)."""

    started = False

    def __enter__(self):
        Recording.started = True
        return super().__enter__()


@pytest.fixture
def executor(monkeypatch):
    Recording.started = False
    monkeypatch.setattr(cli_sweep, "_executor", lambda args, todo: Recording())
    return Recording


def _write(folder: Path, text: str) -> Path:
    (folder / "wp.csv").write_text(WAYPOINTS)
    (folder / "far.csv").write_text(FAR)
    spec = folder / "spec.toml"
    spec.write_text(text)
    return spec


def _normal_error(capsys, argv: list[str]) -> str:
    """The error line of the normal command (exit 2), without ``spacearm: error: ``."""
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    return err.removeprefix("spacearm: error: ").strip()


@pytest.mark.parametrize(
    ("head", "options", "parameters", "normal"),
    [
        ("draws = 4\n", 'waypoints = "far.csv"\nrate = 20\n', '"payload" = {uniform = [1, 5], seed = 1}\n',
         ["torques", "far.csv", "--rate", "20", "--payload", "3"]),
        ("", 'waypoints = "wp.csv"\nrate = 20\nframe = "nope"\n', '"payload" = {values = [1, 2]}\n',
         ["torques", "wp.csv", "--rate", "20", "--frame", "nope"]),
    ],
    ids=["unreachable-waypoint", "unknown-frame"],
)  # fmt: skip
def test_an_option_that_fails_every_sample_is_refused_in_one_line(tmp_path, capsys, executor, head, options,
                                                                  parameters, normal):  # fmt: skip
    spec = _write(tmp_path, f'command = "torques"\n{head}[options]\n{options}[parameters]\n{parameters}')
    expected = _normal_error(capsys, [normal[0], str(tmp_path / normal[1]), *normal[2:]])
    before = snapshot(tmp_path)
    line = refused(capsys, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet")],
                   f"{spec}: options: every sample fails the same way", "fix the options")  # fmt: skip
    assert expected in line, (expected, line)  # the normal command's own words, naming the option
    assert_unchanged(before, tmp_path)  # no table, no parts folder
    assert not executor.started  # refused before the workers start


def test_a_simulate_start_outside_a_joints_range_is_refused_with_the_commands_error(tmp_path, capsys, executor):
    spec = _write(tmp_path, 'command = "simulate"\n[options]\ntorque = [0, 0, 0]\nq0 = [9, 0, 0]\nduration = 0.1\n'
                  '[parameters]\n"link.link2.mass_scale" = {values = [1.0, 1.1]}\n')  # fmt: skip
    before = snapshot(tmp_path)
    refused(capsys, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--json"],
            "every sample fails the same way (samples 0 and 1", "q1 = 9 is outside joint 1's range")  # fmt: skip
    assert_unchanged(before, tmp_path)
    assert not executor.started


def test_a_sample_of_one_value_that_fails_is_every_sample(tmp_path, capsys, executor):
    """No parameter varies (a one-value grid, twice): the samples are all sample 0, and so is its failure."""
    spec = _write(tmp_path, 'command = "torques"\n[options]\nwaypoints = "wp.csv"\n[parameters]\n'
                  "rate = {values = [1e12, 1e12]}\n")  # fmt: skip
    before = snapshot(tmp_path)
    refused(capsys, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet")],
            "the samples' parameters do not vary", "MAX_PROFILE_ROWS")  # fmt: skip
    assert_unchanged(before, tmp_path)


@pytest.mark.parametrize(
    ("rates", "failed"),
    [([1e12, 10, 20], [True, False, False]),  # sample 0 fails, the probe (another rate) does not
     ([1e12, 2e12], [True, True])],  # both fail, each naming its own rate: the values' failure, not the spec's
)  # fmt: skip
def test_a_value_dependent_failure_stays_an_error_row(tmp_path, capsys, executor, rates, failed):
    spec = _write(tmp_path, f'command = "torques"\n[options]\nwaypoints = "wp.csv"\n[parameters]\nrate = {{values = '
                  f"{rates}}}\n")  # fmt: skip
    capsys.readouterr()
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    rows = pq.read_table(tmp_path / "r.parquet").to_pylist()
    assert [r["sample"] for r in rows] == list(range(len(rates)))
    assert [r["error"] is not None for r in rows] == failed
    for r in rows:
        if r["error"] is not None:
            assert "MAX_PROFILE_ROWS" in r["error"] and f"{r['rate']:g} Hz" in r["error"] and r["peak_power"] is None
        else:
            assert r["peak_power"] is not None
    assert summary["failed"] == sum(failed)
    assert executor.started == (len(rates) > 2)  # samples 0 and 1 ran in this process: no workers for nothing


def test_the_probe_differs_from_sample_0_in_every_varying_parameter():
    """Worked by hand: grid a (1, 2) x b (3, 4), the first parameter slowest, 3 draws of c each, d constant.

    Sample g * 3 + k is grid point g = (a, b) in the order (1, 3), (1, 4), (2, 3), (2, 4) with draw k; the
    first sample with a = 2, b = 4 and a draw other than draw 0 is grid point 3, draw 1: sample 10.
    """
    grid = [(1.0, 3.0), (1.0, 4.0), (2.0, 3.0), (2.0, 4.0)]
    draws = [0.11, 0.52, 0.93]
    samples = [{"a": a, "b": b, "c": c, "d": 5.0} for a, b in grid for c in draws]
    assert probe_index(samples) == 10
    assert probe_index([{"a": 1.0, "d": 5.0}] * 3) == 0  # nothing varies
    assert probe_index([{"a": 1.0}, {"a": 1.0}, {"a": 2.0}]) == 2


def test_an_input_error_of_sample_0_alone_and_a_failed_computation_are_not_the_specs(monkeypatch):
    """The criterion on made-up failures: only the same input error at sample 0 and at its probe refuses."""
    from spacearm_pin.exceptions import SpacearmError, SpacearmRuntimeError
    from spacearm_pin.sweep import runners
    from spacearm_pin.sweep.commands import SweepJob
    from spacearm_pin.sweep.first_samples import EverySampleFailsError, run_first_samples

    job = SweepJob("plan", {}, (("speed", ("speed",), None, None),), ("points",), 3)
    samples = [{"speed": 0.1}, {"speed": 0.2}, {"speed": 0.3}]

    def check(failure, refuses: bool, computed: list[int]):
        calls = []

        def runner(job, s):
            calls.append(s.values["speed"])
            error = failure(s.values["speed"])
            if error is not None:
                raise error
            return {"points": 1.0}

        monkeypatch.setitem(runners.RUNNERS, "plan", runner)
        if refuses:
            with pytest.raises(EverySampleFailsError, match="samples 0 and 1"):
                run_first_samples(job, samples, set(), "s.toml")
        else:
            assert [r["sample"] for r in run_first_samples(job, samples, set(), "s.toml")] == computed
        assert calls == [samples[i]["speed"] for i in (computed or [0, 1])]

    check(lambda v: SpacearmError("bad frame"), True, [])
    check(lambda v: SpacearmError(f"speed {v} too low") if v < 0.3 else None, False, [0, 1])
    check(lambda v: SpacearmError("too low") if v < 0.15 else None, False, [0, 1])
    check(lambda v: SpacearmRuntimeError("the integrator failed"), False, [0])  # exit 3: a failed computation
    check(lambda v: ValueError("bad frame"), False, [0])  # not an input error of the toolkit
    check(lambda v: None, False, [0])
    assert run_first_samples(job, samples, {0}, "s.toml") == []  # resumed: sample 0 was checked when computed

"""``verify``'s text is wrapped at the terminal's width (100 without one, never below 60); JSON and Markdown are not."""

from __future__ import annotations

import itertools
import json
import os
import textwrap

import pytest

from spacearm_pin.cli import main

from .test_verify_degenerate import SLIPS


def _text(capsys, *argv):
    code = main(["verify", *argv])
    out, err = capsys.readouterr()
    assert code in (0, 1) and "Traceback" not in err
    return out


@pytest.mark.parametrize(
    "argv",
    [
        ["--model", "paper"],
        ["--model", "closed-form", "--base", "floating", "--samples", "300"],
        ["--model", "slips:zero_column", "--samples", "100"],
    ],
)
def test_every_line_fits_80_columns(capsys, monkeypatch, tmp_path, argv):
    (tmp_path / "slips.py").write_text(textwrap.dedent(SLIPS))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("COLUMNS", "200")
    wide = _text(capsys, *argv)
    assert max(len(line) for line in wide.splitlines()) > 100  # there is something to wrap
    monkeypatch.setenv("COLUMNS", "80")
    out = _text(capsys, *argv)
    lines = out.splitlines()
    assert max(len(line) for line in lines) <= 80, max(lines, key=len)  # no unbreakable token in practice
    # nothing lost: the same words in the same order
    assert out.split()[:-2] == wide.split()[:-2]  # but the timing "(0.29 s)"
    # continuation lines are indented deeper than the line they continue
    for before, line in itertools.pairwise(lines):
        if line.startswith("         ") and not before.startswith("         "):
            assert len(line) - len(line.lstrip()) > len(before) - len(before.lstrip())


def test_width_floor_and_fallback(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "30")
    narrow = _text(capsys, "--model", "paper")
    assert max(len(line) for line in narrow.splitlines()) == 60  # never below 60
    monkeypatch.delenv("COLUMNS")

    def no_terminal(*args):
        raise OSError("not a terminal")

    monkeypatch.setattr(os, "get_terminal_size", no_terminal)
    default = _text(capsys, "--model", "paper")
    assert 90 < max(len(line) for line in default.splitlines()) <= 100


def test_json_and_report_are_not_wrapped(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("COLUMNS", "80")
    report = tmp_path / "r.md"
    out = _text(capsys, "--model", "paper", "--json", "--report", str(report))
    data = json.loads(out)
    detail = {c["name"]: c["detail"] for c in data["structural"]}["energy_balance"]
    assert len(detail) > 100 and "\n" not in detail
    assert max(len(line) for line in report.read_text().splitlines()) > 200

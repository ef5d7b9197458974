"""Progress on stderr: only on a terminal, never when the command does not want it."""

from __future__ import annotations

import io

import pytest

from spacearm_pin import progress


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.fixture(autouse=True)
def _progress_off_after():
    yield
    progress.configure(False)


def test_off_when_stderr_is_not_a_terminal(monkeypatch):
    stream = io.StringIO()
    monkeypatch.setattr("sys.stderr", stream)
    assert not progress.configure(True)
    progress.stage("working")
    with progress.bar(10, "states") as advance:
        advance(10)
    assert stream.getvalue() == ""


def test_off_when_not_wanted_even_on_a_terminal(monkeypatch):
    stream = _Terminal()
    monkeypatch.setattr("sys.stderr", stream)
    assert not progress.configure(False)
    progress.stage("working")
    assert stream.getvalue() == ""


def test_stage_and_bar_on_a_terminal(monkeypatch):
    stream = _Terminal()
    monkeypatch.setattr("sys.stderr", stream)
    assert progress.configure(True, prefix="spacearm reproduce")
    progress.stage("the sec. 2.1 runs")
    with progress.bar(4, "sweep", unit="sample") as advance:
        for _ in range(4):
            advance(1)
    text = stream.getvalue()
    assert "spacearm reproduce: the sec. 2.1 runs\n" in text
    assert "sweep:" in text and "/4 [" in text and "sample/s" in text  # tqdm redraws at most every 0.1 s


def test_bar_is_drawn_on_a_terminal_that_reports_no_width(monkeypatch):
    stream = _Terminal()
    monkeypatch.setattr("sys.stderr", stream)
    monkeypatch.setenv("COLUMNS", "0")
    monkeypatch.setattr("os.get_terminal_size", lambda *a: __import__("os").terminal_size((0, 0)))
    progress.configure(True)
    with progress.bar(3, "rows", unit="row") as advance:
        advance(3)
    assert "rows:" in stream.getvalue() and "/3 [" in stream.getvalue()

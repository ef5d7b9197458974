"""Checks of a refused command line: exit 2, nothing on stdout, one ``spacearm: error:`` line on stderr."""

from __future__ import annotations

from collections.abc import Sequence


def check_refusal(code: int, out: str, err: str, *fragments: str, status: int = 2) -> str:
    """Assert that a finished command was refused: ``status``, no output, one error line naming ``fragments``.

    Returns:
        The error line (with its newline).
    """
    assert code == status and out == "", (code, out)
    assert err.count("\n") == 1 and err.startswith("spacearm: error: ") and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, err
    return err


def refused(capsys, argv: Sequence[str], *fragments: str, status: int = 2) -> str:
    """Run ``spacearm argv`` in this process and :func:`check_refusal` what it printed."""
    from spacearm_pin.cli import main

    capsys.readouterr()
    code = main(list(argv))
    out, err = capsys.readouterr()
    return check_refusal(code, out, err, *fragments, status=status)

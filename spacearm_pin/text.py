r"""One-line messages: quoting paths and values so that an error always fits on one line.

A path may hold any character but ``/`` and NUL, a newline included; printed bare, such a
path would split the one-line error the command line promises. :func:`quote` shows a path
the way Python's ``repr`` shows a string (quotes, ``\n``, ``\x1b``, ...), and
:func:`one_line` makes any message safe to print as one line.
"""

from __future__ import annotations

import math
import os
from pathlib import PurePath


def quote(path: str | os.PathLike[str] | bytes) -> str:
    r"""A path (or any text) quoted for a one-line message, e.g. ``'/tmp/a b'``, ``'x\ny.csv'``.

    Args:
        path: a path, a string or bytes.

    Returns:
        Its ``repr``-style text: in quotes, with control and non-printable characters escaped.
    """
    if isinstance(path, bytes):
        path = os.fsdecode(path)
    elif isinstance(path, PurePath | os.PathLike):
        path = os.fspath(path)
        if isinstance(path, bytes):
            path = os.fsdecode(path)
    return repr(str(path))


def one_line(text: str) -> str:
    """``text`` with every character that could end a line or garble a terminal escaped.

    Everything :meth:`str.isprintable` rejects (newlines, carriage returns, tabs, escape,
    U+2028, ...) becomes its backslash escape, so ``str.splitlines()`` of the result has one
    element and the message stays on one line of the terminal.
    """
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)


def _strict_json_value(value: object) -> object:
    """``value`` with every non-finite float (nan, inf) replaced by ``None``, recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: _strict_json_value(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_strict_json_value(item) for item in value]
    return value


def json_text(value: object, indent: int | None = 2) -> str:
    """``value`` as strict JSON text (RFC 8259): a NaN or infinity is written ``null``.

    Python's :func:`json.dumps` writes ``NaN`` and ``Infinity``, which strict readers
    (``jq``, JavaScript's ``JSON.parse``) refuse; every ``--json`` output goes through here.

    Args:
        value: dicts, lists, strings, numbers (numpy scalars are not converted: give floats).
        indent: as for :func:`json.dumps`.
    """
    import json

    return json.dumps(_strict_json_value(value), indent=indent, allow_nan=False)

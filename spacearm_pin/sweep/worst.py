"""The worst sample's URDF (``R.worst.urdf`` beside ``R.parquet``): written marked, replaced only when ours.

A sweep with link parameters writes the URDF of its worst sample beside its results, so that
the summary's command line reruns that sample as a normal command. The name is derived from
``--out``, never given by the user: a file of that name that the sweep did not write must not be
replaced. So the file carries :data:`MARK` as a comment right after its XML declaration (XML
allows comments there; Pinocchio's and yourdfpy's parsers skip them), and an existing file is
replaced only when :func:`is_worst_urdf` finds the mark there.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

#: The start of the comment that marks a worst-sample URDF written by a sweep.
MARK = "<!-- spacearm sweep: the worst sample's URDF"
#: Bytes read to look for the mark (the declaration and the comment come first).
MARK_WINDOW = 4096


def worst_urdf_path(out: Path) -> Path:
    """Where a sweep writing ``out`` (``R.parquet``) puts its worst sample's URDF: ``R.worst.urdf``."""
    return out.with_suffix(".worst.urdf")


def worst_urdf_text(urdf_text: str, changes: Sequence[tuple[str, str, Any]], results: Path) -> str:
    """The URDF text of the worst sample (its links' inertials changed), marked as a sweep's output.

    Args:
        urdf_text: the spec's URDF.
        changes: ``(link, what, value)`` of the worst sample
            (:func:`~spacearm_pin.sweep.links.with_link_parameters`).
        results: the sweep's Parquet file (named in the mark).
    """
    from .links import with_link_parameters

    declaration, _, rest = with_link_parameters(urdf_text, changes).partition("\n")
    name = results.name.replace("--", "-")  # "--" may not appear inside an XML comment
    comment = f"{MARK} of {name}; the next sweep writing {name} replaces it: copy it elsewhere to keep it -->"
    return f"{declaration}\n{comment}\n{rest}"


def is_worst_urdf(path: Path) -> bool:
    """True when ``path`` is a worst-sample URDF a sweep wrote (:data:`MARK` on its second line).

    A file that cannot be read, a FIFO or a device, and any file without the mark are not.
    """
    from ..atomic import input_problem

    if input_problem(path) is not None:  # not a regular file: never opened (a FIFO would block)
        return False
    try:
        with open(path, encoding="utf-8", errors="replace") as handle:
            head = handle.read(MARK_WINDOW)
    except OSError:
        return False
    lines = head.split("\n", 2)
    return len(lines) >= 2 and lines[0].startswith("<?xml") and lines[1].startswith(MARK)

"""The SRDF-style file of collision pairs to disable or enable (``--collision-pairs``)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from ..exceptions import CollisionPairsError

#: Largest collision-pairs file read [bytes].
MAX_PAIRS_FILE_BYTES = 10_000_000


def read_collision_pairs(path: str | Path, links: set[str]) -> tuple[set[frozenset[str]], set[frozenset[str]]]:
    """The pairs an SRDF-style file disables and enables.

    Args:
        path: the file: a root element (``<robot>``) holding ``<disable_collisions link1= link2=/>``
            and ``<enable_collisions link1= link2=/>`` elements (other elements are ignored).
        links: the robot's link names.

    Returns:
        ``(disabled, enabled)``: sets of link-name pairs.

    Raises:
        CollisionPairsError: the file is missing, not a regular file (a FIFO, a device), too
            large, not XML, or names an unknown link.
    """
    from ..atomic import input_problem

    problem = input_problem(str(path))
    if problem is not None and problem != "file not found":  # a FIFO would block, /dev/zero has no end
        raise CollisionPairsError(str(path), f"{problem}, expected an SRDF file")
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_PAIRS_FILE_BYTES:
            raise CollisionPairsError(str(path), f"{size} bytes, expected at most {MAX_PAIRS_FILE_BYTES}")
        root = ET.fromstring(path.read_bytes())
    except OSError as exc:
        raise CollisionPairsError(str(path), f"cannot read it ({exc.strerror or exc})") from None
    except ET.ParseError as exc:
        raise CollisionPairsError(str(path), f"not well-formed XML ({exc})") from None
    found: dict[str, set[frozenset[str]]] = {"disable_collisions": set(), "enable_collisions": set()}
    for element in root.iter():
        if element.tag not in found:
            continue
        pair = element.get("link1"), element.get("link2")
        for name in pair:
            if name is None:
                raise CollisionPairsError(str(path), f"<{element.tag}> without link1 and link2 attributes")
            if name not in links:
                known = ", ".join(sorted(links))
                raise CollisionPairsError(str(path), f"<{element.tag}> names link {name!r}, not in the robot ({known})")
        found[element.tag].add(frozenset(pair))  # type: ignore[arg-type]
    return found["disable_collisions"], found["enable_collisions"]

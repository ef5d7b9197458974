"""Whether the paper's motions touch the satellite or the arm itself (the arm on its pedestal)."""

from __future__ import annotations

from typing import Any

import numpy as np


def contact_claim(
    claims: list, robot, motions: list[dict[str, Any]], sim_motions: dict[str, tuple[np.ndarray, np.ndarray]]
) -> dict[str, Any]:
    """Sweep every motion of the reproduction for contacts and add the claim.

    Args:
        claims: appended to, one :class:`~spacearm_pin.reproduce.run.Claim`.
        robot: the arm (fixed base).
        motions: the reproduction's 3-D motions (``title``, ``t``, ``q``): sec. 2.2 and the planners.
        sim_motions: the six runs of sec. 2.1, title -> (t [s], shape (N,); q [rad], shape (N, 3)).

    Returns:
        ``{"motions": {title: first contact or None}}`` and the pairs checked, JSON-ready.
    """
    from ..model.collision import load_collision_model
    from ..motion.contacts import RESOLUTION_M, check_motion
    from .run import CONFIRMED, REFUTED, Claim

    collision = load_collision_model(robot.path, robot.model)
    assert collision is not None  # the arm's URDF has its collision geometry
    runs = [(title, np.asarray(t), np.asarray(q)) for title, (t, q) in sim_motions.items()]
    runs += [(m["title"], np.asarray(m["t"]), np.asarray(m["q"])) for m in motions]
    found: dict[str, Any] = {}
    for title, t, q in runs:
        first = check_motion(collision, t, q).first
        found[title] = None if first is None else first.to_dict()
    touching = {title: c for title, c in found.items() if c is not None}
    parts = "; ".join(
        f"{title}: {c['links'][0]} touches {c['links'][1]} at {c['t_s']:.3g} s ({c['depth_m'] * 1e3:.3g} mm deep)"
        for title, c in touching.items()
    )
    claims.append(
        Claim(
            "contacts", "2.1, 2.2, 3", "the paper's motions are physically possible: the arm touches neither the "
            "satellite nor itself", REFUTED if touching else CONFIRMED,
            f"{len(runs)} motions swept for contacts to {RESOLUTION_M:g} m along the whole motion (the arm on a 0.5 m "
            "pedestal on the satellite's top face, an assumption: the paper gives no mounting; "
            f"{collision.pair_count} pairs of bodies checked): "
            + (f"{len(touching)} touch: {parts}" if touching else "none touches anything"),
            numbers={"motions": found, **collision.summary()},
        )
    )  # fmt: skip
    return {"motions": found, **collision.summary()}

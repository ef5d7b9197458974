"""Contacts along a whole motion: a certified sweep between the rows, not a check of the rows.

The motion checked is the joint path through the rows, each joint moving linearly in time
between two rows (the rows of ``torques`` and ``simulate`` are dense: at 1 kHz a C² path departs
from that chord by ``|q̈| dt² / 8``, 1e-7 rad at 1 rad/s²). Between two configurations a point of
one body moves relative to the other at most ``B = Σ_j lever_j |Δq_j|`` (summed over the rows in
between: the path's length in each joint), with ``lever_j`` from
:attr:`~spacearm_pin.model.collision.CollisionModel.levers`. The clearance ``d`` is 1-Lipschitz in
that motion, so an interval whose end clearances satisfy ``d_a + d_b > B`` is free of contact
everywhere inside it (conservative advancement). Any other interval is halved, between the rows
too, until it is certified or until ``B`` falls below :data:`RESOLUTION_M`; a contact of that
interval is then reported. So no penetration deeper than ``RESOLUTION_M / 2`` is ever skipped,
however thin the bodies and however far the rows apart, and a reported contact is either a
sampled penetration (coal's signed distance < 0) or bodies within ``RESOLUTION_M`` of each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model.collision import CollisionModel

#: Resolution [m] of the sweep: bodies closer than this count as touching; no deeper contact is missed.
RESOLUTION_M = 1e-4


@dataclass(frozen=True)
class Contact:
    """The first contact of a motion.

    Attributes:
        link_a, link_b: the two bodies.
        geometries: the names of their two geometries that touch.
        t_s: when it starts [s] (to within the time in which the bodies move ``RESOLUTION_M``).
        depth_m: the deepest penetration of that pair from then on while it lasts [m], sampled at
            the rows (0: the bodies touch within the resolution).
        q_rad: the joint angles at ``t_s``, shape (nv,).
    """

    link_a: str
    link_b: str
    geometries: tuple[str, str]
    t_s: float
    depth_m: float
    q_rad: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "links": [self.link_a, self.link_b], "geometries": list(self.geometries), "t_s": self.t_s,
            "depth_m": self.depth_m, "q_rad": [float(x) for x in self.q_rad],
        }  # fmt: skip


@dataclass
class ContactReport:
    """What the sweep found: the first contact, or none, and what was checked.

    Attributes:
        collision: the checked model (pairs, exclusions).
        first: the first contact, or ``None``.
        evaluations: distance evaluations (each of every checked pair; while the first contact's depth
            is followed, of its pair alone).
        resolution_m: :data:`RESOLUTION_M` as used.
    """

    collision: CollisionModel
    first: Contact | None
    evaluations: int
    resolution_m: float = RESOLUTION_M

    @property
    def contact_free(self) -> bool:
        """True when the motion touches nothing."""
        return self.first is None

    def summary(self) -> dict[str, Any]:
        """JSON-ready: ``contact_free``, ``first_contact`` (or ``None``), the pairs, the resolution."""
        return {
            "contact_free": self.contact_free,
            "first_contact": None if self.first is None else self.first.to_dict(),
            "resolution_m": self.resolution_m,
            "distance_evaluations": self.evaluations,
            **self.collision.summary(),
        }

    def line(self) -> str:
        """One line for a terminal summary."""
        return format_contacts(self.summary())


def format_contacts(summary: dict[str, Any]) -> str:
    """The summary's contact line, from :meth:`ContactReport.summary` (or ``None``: no geometry)."""
    pairs = len(summary["checked_pairs"])
    first = summary["first_contact"]
    if first is None:
        return (
            f"contacts: none ({pairs} pairs checked along the whole motion to {summary['resolution_m']:g} m, "
            f"{len(summary['excluded_pairs'])} excluded)"
        )
    a, b = (f"{link} ({geometry})" if geometry != link else link
            for link, geometry in zip(first["links"], first["geometries"], strict=True))  # fmt: skip
    return (
        f"CONTACT: {a} touches {b} at t = {first['t_s']:.6g} s, penetration {first['depth_m']:.4g} m "
        f"({pairs} pairs checked to {summary['resolution_m']:g} m)"
    )


@dataclass
class ContactSweep:
    """The sweep, fed block by block (``torques`` streams its rows); stops at the first contact.

    Attributes:
        collision: the collision model.
        resolution: :data:`RESOLUTION_M`.
    """

    collision: CollisionModel
    resolution: float = RESOLUTION_M
    first: Contact | None = None
    evaluations: int = 0
    _last: tuple[float, np.ndarray, np.ndarray] | None = field(default=None, repr=False)
    _open: int | None = field(default=None, repr=False)  # the contact's pair, while its depth is followed
    _depth: float = 0.0

    def _distances(self, q: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        return self.collision.distances(q)

    def feed(self, t: np.ndarray, q: np.ndarray) -> None:
        """Check the motion through more rows.

        Args:
            t: times [s], shape (rows,), increasing, continuing the rows fed before.
            q: joint angles [rad or m], shape (rows, nv).
        """
        t = np.asarray(t, dtype=float)
        if len(t) == 0 or self.collision.pair_count == 0:
            return
        q = np.asarray(q, dtype=float).reshape(len(t), -1)
        if self._open is not None:
            self._follow(q)
            return
        if self.first is not None:
            return
        if self._last is None:
            d0 = self._distances(q[0])
            self._last = (float(t[0]), q[0].copy(), d0)
            if np.any(d0 < self.resolution):
                self._found(float(t[0]), q[0], d0)
                self._follow(q[1:])
                return
        t_prev, q_prev, d_prev = self._last
        times = np.concatenate([[t_prev], t])
        rows = np.vstack([q_prev, q])
        cached = {0: d_prev}
        travel = np.vstack([np.zeros(rows.shape[1]), np.cumsum(np.abs(np.diff(rows, axis=0)), axis=0)])
        hit = self._rows(times, rows, travel, cached, 0, len(times) - 1)
        if hit is not None:
            index = int(np.searchsorted(times, self.first.t_s if self.first else hit, side="right"))
            self._follow(rows[index:])
            return
        self._last = (float(times[-1]), rows[-1].copy(), cached[len(times) - 1])

    def _get(self, rows: np.ndarray, cached: dict[int, np.ndarray], i: int) -> np.ndarray:
        if i not in cached:
            cached[i] = self._distances(rows[i])
        return cached[i]

    def _rows(self, times, rows, travel, cached, i: int, j: int) -> float | None:
        """Search rows ``i..j`` left first; the time of the first contact, or ``None``."""
        stack = [(i, j)]
        levers = self.collision.levers
        while stack:
            a, b = stack.pop()
            da, db = self._get(rows, cached, a), self._get(rows, cached, b)
            bound = levers @ (travel[b] - travel[a])
            if np.all(da + db > bound):
                continue
            if b - a > 1:
                m = (a + b) // 2
                stack.extend([(m, b), (a, m)])
                continue
            hit = self._between(times[a], times[b], rows[a], rows[b], da, db)
            if hit is not None:
                return hit
        return None

    def _between(self, ta, tb, qa, qb, da, db) -> float | None:
        """Bisect between two rows (the joints linear in time); the first contact's time, or ``None``."""
        step = np.abs(qb - qa)
        full = self.collision.levers @ step
        stack = [(0.0, 1.0, da, db)]
        while stack:
            sa, sb, d_a, d_b = stack.pop()
            bound = full * (sb - sa)
            if np.all(d_a + d_b > bound):
                continue
            failing = ~(d_a + d_b > bound)
            if np.all(bound[failing] < self.resolution):
                q_a = qa + sa * (qb - qa)
                self._found(ta + sa * (tb - ta), q_a, np.minimum(d_a, d_b), failing)
                return ta + sa * (tb - ta)
            sm = 0.5 * (sa + sb)
            qm = qa + sm * (qb - qa)
            dm = self._distances(qm)
            stack.extend([(sm, sb, dm, d_b), (sa, sm, d_a, dm)])  # the left half first: the earliest contact
        return None

    def _found(self, t: float, q: np.ndarray, d: np.ndarray, among: np.ndarray | None = None) -> None:
        candidates = np.where(np.ones(len(d), bool) if among is None else among)[0]
        pair = int(candidates[np.argmin(d[candidates])])
        a, b = self.collision.pair_links[pair]
        self._open, self._depth = pair, max(0.0, -float(d[pair]))
        geometries = self.collision.pair_geometries[pair] if self.collision.pair_geometries else (a, b)
        self.first = Contact(a, b, geometries, float(t), self._depth, np.array(q, dtype=float))

    def _follow(self, q: np.ndarray) -> None:
        """The contact's depth at the rows after it, while it lasts (the open pair only, not every row)."""
        if self._open is None or self.first is None:
            return
        from dataclasses import replace

        from .contact_follow import follow_contact

        pair, rows = self._open, np.asarray(q, dtype=float)
        found = follow_contact(
            lambda i: self.collision.pair_distance(rows[i], pair), self.collision.levers[pair], rows, self._depth,
            self.resolution,
        )  # fmt: skip
        self.evaluations += found.evaluations
        self._depth = found.depth_m
        if found.end is not None:
            self._open = None
        self.first = replace(self.first, depth_m=self._depth)

    def report(self) -> ContactReport:
        """What the sweep found so far."""
        return ContactReport(self.collision, self.first, self.evaluations, self.resolution)


def check_motion(collision: CollisionModel, t: np.ndarray, q: np.ndarray) -> ContactReport:
    """Sweep a whole motion for contacts.

    Args:
        collision: the robot's collision model.
        t: times [s], shape (rows,), increasing.
        q: joint angles [rad or m], shape (rows, nv).

    Returns:
        The :class:`ContactReport`.
    """
    sweep = ContactSweep(collision)
    sweep.feed(t, q)
    return sweep.report()

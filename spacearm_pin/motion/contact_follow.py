"""Following an open contact through a block of rows: its end and its depth, without every row.

Once the sweep of :mod:`~spacearm_pin.motion.contacts` has found the first contact, the report
gives that pair's deepest penetration over the rows while the contact lasts: the depth is
``max(-d_i)`` over the rows ``i`` before the first row that ends it (``d_i > 0`` once a
penetration was sampled, else ``d_i >= resolution``). The straightforward way evaluates the pair
at every row; a motion that stays inside the satellite for 8 s at 1 kHz then costs 8 000
evaluations of every pair (0.2 s). This module gives the same end row and the same depth (the
same sampled row's distance, so the same bits) from a few hundred evaluations of the open pair.

Between two rows ``a < b`` the pair's clearance at any row ``i`` in between satisfies
``|d_i - d_a| <= B_ai`` and ``|d_i - d_b| <= B_ib`` with ``B = lever . travel`` (the joints' path
length times the pair's levers, as in the sweep), so ``(d_a + d_b - B_ab) / 2 <= d_i <= (d_a +
d_b + B_ab) / 2``. An interval whose bounds exclude the end condition needs no row inside it
evaluated to find the end (a left-first bisection finds the first row that ends the contact);
an interval whose lower bound is above the deepest sampled penetration cannot hold a deeper
row (branch and bound, deepest candidate first). Coal's GJK/EPA distances are exact only to
their tolerance: the bounds are widened by :data:`FOLLOW_SLACK_M`, except between rows whose
joint angles are all identical (the same configuration gives the same distance).
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: Widening [m] of the Lipschitz bounds for coal's distance error: two evaluations of one pair at
#: configurations 1e-9 rad apart differ by up to 2.6e-6 m on the arm and the UR5 (coal's GJK and EPA
#: tolerances are 1e-6); the widening is four times that.
FOLLOW_SLACK_M = 1e-5


@dataclass(frozen=True)
class Follow:
    """What following the contact through a block of rows found.

    Attributes:
        end: the first row (index in the block) that ends the contact, or ``None``: it lasts
            through the whole block.
        depth_m: the deepest penetration [m] so far: the given depth and every row before ``end``.
        evaluations: distances of the pair evaluated.
    """

    end: int | None
    depth_m: float
    evaluations: int


class _Rows:
    """The pair's clearance at the rows of a block, evaluated on demand, and its bounds between rows."""

    def __init__(self, distance: Callable[[int], float], lever: np.ndarray, q: np.ndarray, slack: float) -> None:
        step = np.abs(np.diff(q, axis=0))
        self.travel = np.concatenate([[0.0], np.cumsum(step @ lever)])  # [m]: the bound from row 0
        self.moves = np.concatenate([[0], np.cumsum(np.any(step != 0.0, axis=1))])  # rows that changed
        self.distance, self.slack = distance, slack
        self.known: dict[int, float] = {}

    def d(self, i: int) -> float:
        if i not in self.known:
            self.known[i] = float(self.distance(i))
        return self.known[i]

    def bounds(self, a: int, b: int) -> tuple[float, float]:
        """Lower and upper bounds [m] of the clearance at the rows strictly between ``a`` and ``b``."""
        da, db = self.d(a), self.d(b)
        if self.moves[b] == self.moves[a]:  # the same configuration all along
            return da, da
        reach = float(self.travel[b] - self.travel[a])
        return 0.5 * (da + db - reach) - self.slack, 0.5 * (da + db + reach) + self.slack

    def first(
        self, lo: int, hi: int, ends: Callable[[float], bool], inside: Callable[[float, float], bool]
    ) -> int | None:
        """The first row of ``lo..hi`` (inclusive) with ``ends(d)``, or ``None``.

        ``inside(lower, upper)`` is False only when no clearance within those bounds can end.
        """
        if ends(self.d(lo)):
            return lo
        stack = [(lo, hi)]
        while stack:
            a, b = stack.pop()
            if b - a > 1 and inside(*self.bounds(a, b)):
                m = (a + b) // 2
                stack.extend([(m, b), (a, m)])  # the left half first: the earliest row
                continue
            if b > a and ends(self.d(b)):
                return b
        return None

    def deepest(self, end: int, depth: float) -> float:
        """The deepest penetration [m] over the rows before ``end``, at least ``depth``."""
        anchors = sorted(i for i in self.known if i <= end)
        best = depth
        for i in anchors:
            if i < end:
                best = max(best, -self.known[i])
        heap = [(self._key(a, b), a, b) for a, b in itertools.pairwise(anchors) if b - a > 1]
        heapq.heapify(heap)
        while heap:
            lower, a, b = heapq.heappop(heap)
            if -lower <= best:  # the deepest candidate left cannot beat the deepest sampled
                break
            m = (a + b) // 2
            best = max(best, -self.d(m))
            for x, y in ((a, m), (m, b)):
                if y - x > 1:
                    heapq.heappush(heap, (self._key(x, y), x, y))
        return best

    def _key(self, a: int, b: int) -> float:
        lower = self.bounds(a, b)[0]
        return lower if not math.isnan(lower) else -math.inf  # a NaN bound proves nothing: look inside


def follow_contact(
    distance: Callable[[int], float],
    lever: np.ndarray,
    q: np.ndarray,
    depth: float,
    resolution: float,
    slack: float = FOLLOW_SLACK_M,
) -> Follow:
    """Follow an open contact through a block of rows.

    Args:
        distance: the pair's signed distance [m] at row ``i`` of the block.
        lever: the pair's levers, shape (nv,) [m per rad, or m per m].
        q: the block's joint angles [rad or m], shape (rows, nv).
        depth: the deepest penetration so far [m] (0: none sampled yet).
        resolution: the sweep's resolution [m] (a contact without penetration ends at that clearance).
        slack: the widening of the bounds [m].

    Returns:
        The :class:`Follow`: the row that ends the contact and the depth, exactly those of a loop
        over every row (up to coal's error beyond ``slack``).
    """
    n = len(q)
    if n == 0:
        return Follow(None, depth, 0)
    rows = _Rows(distance, np.asarray(lever, dtype=float), np.asarray(q, dtype=float), slack)
    last = n - 1

    def positive(d: float) -> bool:
        return d > 0.0

    def may_be_positive(lower: float, upper: float) -> bool:
        return not upper <= 0.0

    if depth > 0.0:
        end = rows.first(0, last, positive, may_be_positive)
    else:  # no penetration yet: the contact ends at `resolution`, or, after a penetration, at 0
        inner = rows.first(0, last, lambda d: d < 0.0, lambda lower, upper: not lower >= 0.0)
        end = None
        if inner is None or inner > 0:
            end = rows.first(0, last if inner is None else inner, lambda d: d >= resolution,
                             lambda lower, upper: not upper < resolution)  # fmt: skip
        if end is None and inner is not None and inner < last:
            end = rows.first(inner + 1, last, positive, may_be_positive)
    return Follow(end, rows.deepest(n if end is None else end, depth), len(rows.known))

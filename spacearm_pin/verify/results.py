"""Result types of a verification: per part, per joint, the whole report (all frozen).

The harness (:mod:`.harness`) builds them once; the renderers (:mod:`.report`) and the pytest
helper (:mod:`spacearm_pin.testing`) only read them. Torques are in N m (revolute joints) or N
(prismatic ones); joints are numbered from 1 in Pinocchio's order.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .diagnosis import Term
from .states import StateSet
from .structure import StructuralCheck

#: Parts of a joint torque compared separately (``nonseparable`` is what a rigid-body model cannot have).
PARTS = ("inertial", "velocity", "gravity", "nonseparable")
#: How every robot's base is treated.
BASE_TREATMENT = "fixed (root link welded to the world)"


@dataclass(frozen=True)
class PartError:
    """Largest error of one part at one joint.

    Attributes:
        max_abs: largest absolute error [N m or N].
        max_rel: ``max_abs`` over the joint's torque scale.
        state: index of the state where it occurs.
    """

    max_abs: float = 0.0
    max_rel: float = 0.0
    state: int = -1


@dataclass(frozen=True)
class JointDetail:
    """What the detail states (see :mod:`.detail`) say about one joint.

    Attributes:
        pairs: velocity pair ``(i, j)`` (1-based) -> largest error of the ``qd_i qd_j`` term on
            the detail states [N m or N].
        accelerations: ``j`` (1-based) -> largest error of the ``qdd_j`` term on the detail states.
        nonquadratic_max_abs: largest ``|f(q, 2 qd, 0) - 4 f(q, qd, 0)|`` of the velocity part
            on the detail states [N m or N] (zero for a model quadratic in the velocities).
        diagnosis: ranked hint terms, empty when the joint passes.
        diagnosis_r2: share of the joint's residual the hint explains (``None`` without a hint).
    """

    pairs: dict[tuple[int, int], float] = field(default_factory=dict)
    accelerations: dict[int, float] = field(default_factory=dict)
    nonquadratic_max_abs: float = 0.0
    diagnosis: list[Term] = field(default_factory=list)
    diagnosis_r2: float | None = None


@dataclass(frozen=True)
class JointResult:
    """Everything the harness found at one joint.

    Attributes:
        joint: 1-based joint index.
        name: joint name.
        scale: largest reference torque [N m or N] over all states.
        parts: part name (one of :data:`PARTS`) -> :class:`PartError`.
        total: error of the whole torque.
        ok: True when every part is within tolerance.
        pairs: velocity pair ``(i, j)`` (1-based) -> largest error of that term on the detail
            states [N m or N].
        accelerations: ``j`` (1-based) -> largest error of the ``qdd_j`` term on the detail states.
        nonquadratic_max_abs: largest ``|f(q, 2 qd, 0) - 4 f(q, qd, 0)|`` of the velocity part
            on the detail states (zero for a model quadratic in the velocities).
        diagnosis: ranked hint terms, empty when the joint passes.
        diagnosis_r2: share of the joint's residual the hint explains.
        nonfinite_states: states where the model's torque at this joint was NaN or inf (each
            counts as an infinite error: the joint fails).
        nonfinite_state: index of the first of them, -1 when there is none.
    """

    joint: int
    name: str
    scale: float
    parts: dict[str, PartError]
    total: PartError
    ok: bool = True
    pairs: dict[tuple[int, int], float] = field(default_factory=dict)
    accelerations: dict[int, float] = field(default_factory=dict)
    nonquadratic_max_abs: float = 0.0
    diagnosis: list[Term] = field(default_factory=list)
    diagnosis_r2: float | None = None
    nonfinite_states: int = 0
    nonfinite_state: int = -1

    @property
    def worst_part(self) -> str:
        """The part with the largest relative error."""
        return max(self.parts, key=lambda p: self.parts[p].max_rel)


@dataclass(frozen=True)
class VerificationReport:
    """Result of :func:`~.harness.verify_dynamics`; ``report.passed`` says whether the model matches.

    Attributes:
        model: the model's name.
        urdf: the robot's URDF.
        joint_names: joint names in state order.
        states: the states compared.
        samples: number of random states (the rest are probes).
        rtol: relative tolerance.
        atol: absolute tolerance [N m or N].
        joints: per-joint results.
        structural: structural checks.
        gravity: gravity [m/s^2] of the comparison, in the base frame, shape (3,).
        seconds: wall time of the comparison [s].
        base: how the robot's base is treated (welded to the world, or free on its satellite).
        base_note: for a root link carrying several branches (legged robots, humanoids), what
            that treatment means; empty otherwise.
        corrections: per failing joint, its :class:`~.correction.JointCorrection` in the robot's
            symbols (robots within ``derive``'s limit, fixed base, with the diagnosis on).
    """

    model: str
    urdf: Path
    joint_names: list[str]
    states: StateSet
    samples: int
    rtol: float
    atol: float
    joints: list[JointResult]
    structural: list[StructuralCheck]
    gravity: list[float]
    seconds: float = 0.0
    base: str = BASE_TREATMENT
    base_note: str = ""
    corrections: list[Any] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """True when every joint and every applicable structural check passes."""
        return all(j.ok for j in self.joints) and all(c.passed is not False for c in self.structural)

    @property
    def worst(self) -> JointResult:
        """The joint with the largest relative error of any part."""
        return max(self.joints, key=lambda j: j.parts[j.worst_part].max_rel)

    @property
    def failing(self) -> list[JointResult]:
        """Joints that do not pass."""
        return [j for j in self.joints if not j.ok]

"""The verification harness: a hand model against Pinocchio, joint by joint, term by term.

For every state the model's torque and Pinocchio's are split into an inertial part
(``M qdd``), a velocity part (``C qd``) and a gravity part; each part's error is tracked per
joint with the state where it is worst. On a subset of states the velocity part is split
further by velocity pair ``qd_i qd_j`` and the inertial part by acceleration ``qdd_j``, and a
failing joint gets a diagnosis (see :mod:`.detail`, :mod:`.diagnosis`). Structural checks (see
:mod:`.structure`) run on a few states. The results (:mod:`.results`) are built once, frozen.

A joint passes when every part's largest error is within ``rtol * scale + atol``, where
``scale`` is the joint's largest reference torque over all states.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor, wait
from pathlib import Path
from typing import Any

import numpy as np

from ..constants import DEFAULT_ATOL, DEFAULT_RTOL
from ..exceptions import SpacearmError
from ..finite import quiet_floating_point
from ..model.robot import Robot, load_robot
from .blas import single_blas_thread
from .detail import detail
from .limits import check_gravity, check_rigid_body, check_samples
from .models import DynamicsModel, NonFiniteOutput
from .reference import PinocchioReference
from .results import BASE_TREATMENT, PARTS, JointDetail, JointResult, PartError, VerificationReport
from .states import sample_states
from .structure import StructuralCheck, structural_checks

__all__ = [
    "BASE_TREATMENT",
    "CHUNK",
    "PARTS",
    "STRUCTURE_STATES",
    "JointResult",
    "PartError",
    "VerificationReport",
    "require_moving_joints",
    "verify_dynamics",
]

#: States in one batch (bounds memory; small enough to stay in cache).
CHUNK = 20_000
#: States used for the structural checks.
STRUCTURE_STATES = 40


def verify_dynamics(
    model: DynamicsModel,
    robot: Robot | str | Path | None = None,
    *,
    urdf: str | Path | None = None,
    samples: int = 1000,
    seed: int = 0,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    gravity: Sequence[float] | None = None,
    jobs: int = 1,
    structure: bool = True,
    diagnose: bool = True,
    progress: Callable[[int, int], None] | None = None,
    energy: bool = True,
    reference: Any = None,
) -> VerificationReport:
    """Compare a hand model with Pinocchio on seeded random states and structured probes.

    Args:
        model: the hand model (see :class:`~spacearm_pin.verify.models.DynamicsModel`).
        robot: the robot: a loaded :class:`~spacearm_pin.model.robot.Robot` (used as it is,
            gravity included), or the path of its URDF; ``None`` means the paper's arm.
        urdf: the URDF's path, an alias of ``robot`` (give one of them).
        samples: number of random states (> 0); the probes come on top.
        seed: seed of the random states.
        rtol: relative tolerance, of each joint's largest reference torque.
        atol: absolute tolerance [N m or N].
        gravity: gravity [m/s^2] in the base frame, shape (3,); ``None`` is zero gravity for a
            path, the robot's own gravity for a loaded ``Robot`` (a different value is an error).
        jobs: threads for Pinocchio's batched RNEA.
        structure: run the structural checks.
        diagnose: fit a hint for every failing joint.
        progress: called with ``(done, total)`` states after each batch.
        energy: run the energy balance (the slowest structural check), even when ``structure``
            is False.
        reference: the reference dynamics (default Pinocchio's fixed-base RNEA, CRBA and ABA of
            ``robot``); :class:`~.floating_reference.FloatingReference` for the arm on a free
            satellite (``robot`` then gives the joints, their ranges and names).

    Returns:
        The report.

    Raises:
        SpacearmError: bad ``samples`` or ``seed``, both ``robot`` and ``urdf``, a ``gravity``
            different from a loaded robot's, a robot without moving joints, or a model with
            another number of DOF, a ``gravity`` above :data:`~.limits.MAX_GRAVITY`;
            :class:`~spacearm_pin.finite.TooLargeError` beyond :data:`~.limits.MAX_SAMPLES` states;
            :class:`~spacearm_pin.exceptions.UrdfError` for a robot whose links are not rigid bodies;
            :class:`~.models.ModelError` when the model fails.
    """
    if urdf is not None:
        if robot is not None:
            raise SpacearmError(f"robot {_robot_name(robot)} and urdf {urdf}: expected one of them, not both")
        robot = urdf
    with single_blas_thread(), quiet_floating_point():  # the finite checks report overflows in one line
        return _verify(
            model, robot, samples, seed, rtol, atol, gravity, jobs, structure, diagnose, progress, energy, reference
        )


def _robot_name(robot: Robot | str | Path) -> str:
    return str(robot.path if isinstance(robot, Robot) else robot)


def _resolve_robot(robot: Robot | str | Path | None, gravity: Sequence[float] | None) -> Robot:
    """The robot to verify on: ``robot`` itself when loaded (``gravity`` must match its own), else loaded."""
    if not isinstance(robot, Robot):
        return load_robot(robot, gravity=gravity, with_visuals=False)
    if gravity is None:
        return robot
    own = [float(x) for x in robot.model.gravity.linear]
    try:
        given = np.asarray(gravity, dtype=float)
    except (TypeError, ValueError):
        given = np.zeros(0)
    if given.shape != (3,) or not np.array_equal(given, own):
        shown = [float(x) for x in given] if given.shape == (3,) else repr(gravity)
        raise SpacearmError(
            f"gravity {shown}: the robot {robot.path.name} was loaded with gravity {own} m/s^2; "
            "expected no gravity= (the robot's is used) or the same value"
        )
    return robot


def _verify(
    model: DynamicsModel,
    robot_or_urdf: Robot | str | Path | None,
    samples: int,
    seed: int,
    rtol: float,
    atol: float,
    gravity: Sequence[float] | None,
    jobs: int,
    structure: bool,
    diagnose: bool,
    progress: Callable[[int, int], None] | None,
    energy: bool,
    given_reference: Any = None,
) -> VerificationReport:
    if isinstance(samples, bool) or not isinstance(samples, int | np.integer) or samples <= 0:
        raise SpacearmError(f"samples {samples!r}: expected a whole number of states > 0")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise SpacearmError(f"seed {seed!r}: expected a whole number >= 0")
    start = time.perf_counter()
    if gravity is not None:
        check_gravity(gravity)
    robot = _resolve_robot(robot_or_urdf, gravity)
    require_moving_joints(robot)
    pmodel = robot.model
    nv = pmodel.nv
    check_gravity(pmodel.gravity.linear, "the robot's gravity")
    check_samples(int(samples), nv)
    reference = PinocchioReference(pmodel, jobs=jobs) if given_reference is None else given_reference
    precision_note = ""
    floor = float(getattr(reference, "min_rtol", 0.0))
    if floor > rtol:  # the reference (and any model) cannot be that precise here: never cry wolf
        precision_note = f"; rtol raised from {rtol:.3g} to {floor:.3g}: {getattr(reference, 'precision_note', '')}"
        rtol = floor
    if model.nv != nv:
        raise SpacearmError(f"model {model.name} has {model.nv} DOF, the robot {nv}")
    states = sample_states(pmodel, samples, seed)
    n = len(states)
    check_rigid_body(robot, reference, np.concatenate([states.q[: min(STRUCTURE_STATES, samples)], states.q[samples:]]))

    scale = np.zeros(nv)
    max_abs = {p: np.zeros(nv) for p in (*PARTS, "total")}
    arg = {p: np.zeros(nv, dtype=int) for p in (*PARTS, "total")}
    nonfinite = np.zeros(nv, dtype=int)  # per joint: states where the model gave NaN or inf
    first_nonfinite = np.full(nv, -1)
    finite_rows = np.ones(n, dtype=bool)
    # Pinocchio's batched RNEA releases the GIL: it runs in a worker thread while this one
    # evaluates the hand model on the same batch.
    with ThreadPoolExecutor(max_workers=1) as worker:
        for lo in range(0, n, CHUNK):
            hi = min(n, lo + CHUNK)
            q, qd, qdd = states.q[lo:hi], states.qd[lo:hi], states.qdd[lo:hi]
            pending = worker.submit(reference.terms, q, qd, qdd)
            try:
                with model.keeping_nonfinite():  # NaN on some states is a finding at those joints
                    inertial, velocity, grav, total, nonsep = model.terms(q, qd, qdd)
            except BaseException:
                wait([pending])  # the model's error is the one to report; the worker ends cleanly
                raise
            ref_inertial, ref_velocity, ref_gravity, ref_total = pending.result()
            scale = np.maximum(scale, np.max(np.abs(ref_total), axis=0))
            diffs = {
                "inertial": inertial - ref_inertial,
                "velocity": velocity - ref_velocity,
                "gravity": grav - ref_gravity,
                "nonseparable": nonsep,
                "total": total - ref_total,
            }
            bad = ~np.isfinite(total) | ~np.isfinite(inertial) | ~np.isfinite(velocity) | ~np.isfinite(grav)
            if np.any(bad):
                first = np.where(bad.any(axis=0), np.argmax(bad, axis=0) + lo, -1)
                first_nonfinite = np.where(first_nonfinite < 0, first, first_nonfinite)
                nonfinite += bad.sum(axis=0)
                finite_rows[lo:hi] &= ~bad.any(axis=1)
            for part, diff in diffs.items():
                absd = np.abs(diff)
                absd[~np.isfinite(absd)] = np.inf
                idx = np.argmax(absd, axis=0)
                val = absd[idx, np.arange(nv)]
                better = val > max_abs[part]
                max_abs[part] = np.where(better, val, max_abs[part])
                arg[part] = np.where(better, idx + lo, arg[part])
            if progress is not None:
                progress(hi, n)

    def part_error(part: str, k: int) -> PartError:
        m, s = float(max_abs[part][k]), float(scale[k])
        return PartError(m, m / s if s > 0 else m, int(arg[part][k]))

    if not np.any(finite_rows):  # nothing to compare: the model's own error, as for one that raises
        model.terms(states.q[:1], states.qd[:1], states.qdd[:1])
    parts = [{p: part_error(p, k) for p in PARTS} for k in range(nv)]
    scales = [float(s) for s in scale]
    passing = [all(parts[k][p].max_abs <= rtol * scales[k] + atol for p in PARTS) for k in range(nv)]
    # detail and structure on the states where the model is finite
    good = states if np.all(finite_rows) else states.subset(np.flatnonzero(finite_rows))
    details = _details(model, reference, good, scales, passing, rtol, atol, diagnose, good is not states)
    joints = [
        JointResult(
            joint=k + 1,
            name=robot.joint_names[k],
            scale=scales[k],
            parts=parts[k],
            total=part_error("total", k),
            ok=passing[k],
            pairs=details[k].pairs,
            accelerations=details[k].accelerations,
            nonquadratic_max_abs=details[k].nonquadratic_max_abs,
            diagnosis=details[k].diagnosis,
            diagnosis_r2=details[k].diagnosis_r2,
            nonfinite_states=int(nonfinite[k]),
            nonfinite_state=int(first_nonfinite[k]),
        )
        for k in range(nv)
    ]
    checks: list[StructuralCheck] = []
    if structure or energy:
        sub = good.subset(np.arange(min(STRUCTURE_STATES, len(good))))
        checks = structural_checks(
            model,
            reference,
            sub,
            seed=seed,
            rtol=rtol,
            atol=atol,
            joint_names=robot.joint_names,
            energy=energy,
            static=structure,
        )
    failing = [j.joint for j in joints if not j.ok]
    corrections = []
    if diagnose and failing and given_reference is None:
        from .correction import corrections_for

        corrections = corrections_for(model, robot, failing)
    return VerificationReport(
        corrections=corrections,
        model=model.name,
        urdf=robot.path,
        joint_names=robot.joint_names,
        states=states,
        samples=samples,
        rtol=rtol,
        atol=atol,
        joints=joints,
        structural=checks,
        gravity=[float(x) for x in pmodel.gravity.linear],
        seconds=time.perf_counter() - start,
        base=BASE_TREATMENT if given_reference is None else getattr(given_reference, "base", BASE_TREATMENT),
        base_note=(_base_note(pmodel) if given_reference is None else getattr(given_reference, "note", ""))
        + precision_note,
    )


def _details(
    model: DynamicsModel,
    reference: Any,
    states: Any,
    scales: list[float],
    passing: list[bool],
    rtol: float,
    atol: float,
    diagnose: bool,
    nonfinite_found: bool,
) -> list[JointDetail]:
    """:func:`~.detail.detail`; with ``nonfinite_found``, no detail where the model is NaN at its evaluations.

    Only when the comparison itself found non-finite torques (the joints concerned fail): a
    model finite there but NaN at the detail's own evaluations is the model's error (raised).
    """
    try:
        return detail(model, reference, states, scales, passing, rtol, atol, diagnose)
    except NonFiniteOutput:
        if not nonfinite_found:
            raise
        return [JointDetail() for _ in scales]


def require_moving_joints(robot: Robot) -> None:
    """Raise a one-line error for a robot without moving joints (nothing to verify).

    Raises:
        SpacearmError: names the URDF.
    """
    if robot.model.nv == 0:
        raise SpacearmError(f"URDF {robot.path}: no moving joint (only fixed joints): nothing to verify")


def _base_note(pmodel) -> str:
    """What the fixed base means for a root link carrying several branches (legged robots, humanoids)."""
    roots = [j for j in range(1, pmodel.njoints) if pmodel.parents[j] == 0]
    if len(roots) < 2:
        return ""
    return (
        f"the root link carries {len(roots)} separate branches: if it is a floating body (a legged robot, a "
        "humanoid), it is checked welded to the world, as a fixed-base tree; its 6 floating-base DOF are not checked"
    )

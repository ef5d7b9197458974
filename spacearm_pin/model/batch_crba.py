"""The joint-space inertia matrix of a free-floating tree over many configurations at once.

Pinocchio's ``crba`` is one call per state from Python: at 1.5-2.5 us a state it was most of
``torques --base floating`` and ``verify --base floating`` (Pinocchio 4 has batched
``rneaInParallel`` and ``abaInParallel`` but no batched CRBA). :class:`BatchCrba` computes the
same matrix for N states with numpy operations over the states: the composite rigid-body
algorithm written with every spatial quantity at the base origin in the base axes.

With the base at the identity pose (the reduced dynamics do not depend on the base pose, see
:mod:`.floating_inverse`), body ``i`` of the tree sits at ``(R_i, p_i)`` (axes, origin [m]) in
the base frame; its motion subspace there is ``S_j = [p_j x w_j; w_j]`` for a revolute joint of
axis ``w_j`` and ``[w_j; 0]`` for a prismatic one (linear then angular, Pinocchio's order); the
composite inertia of the subtree of ``j`` about the base origin is ``(m, h = m c, I_O)``, and

    H_b = I_tree(1),   H_bj = I_tree(j) S_j,   H_ij = S_i . I_tree(j) S_j  (i ancestor of j or j).

The system's composite about its own centre of mass ``(M, C, I_C)`` is summed body by body
about ``C`` (no cancellation: see :data:`~.floating_inverse.CANCELLATION_RATIO`). Tested
against ``pinocchio.crba`` on the robots of example-robot-data (``tests/test_batch_crba.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

#: The entries above the diagonal of ``[c]x``: ``(row, column) -> sign`` of ``c[_SKEW_INDEX]``.
_SKEW_ENTRIES = {(0, 1): -1.0, (0, 2): 1.0, (1, 2): -1.0}
_SKEW_INDEX = {(0, 1): 2, (0, 2): 1, (1, 2): 0}
#: |S| components below this are zero when a joint is classified revolute or prismatic.
AXIS_TOL = 1e-12


@dataclass(frozen=True)
class _Joint:
    """One one-DOF joint of the tree: its parent, placement, axis and body."""

    parent: int  # the parent body: 0 the base, k the body of the k-th joint of the list
    idx_q: int
    idx_v: int
    nq: int  # 1, or 2 for an unbounded revolute joint (cos, sin)
    revolute: bool
    rotation: np.ndarray  # placement in the parent body: axes (3, 3)
    translation: np.ndarray  # and origin [m] (3,)
    axis: np.ndarray  # unit axis in the joint frame (3,)
    mass: float  # the body's mass [kg]
    lever: np.ndarray  # its CoM [m] in the joint frame (3,)
    inertia: np.ndarray  # its rotational inertia [kg m^2] about the CoM, joint axes (3, 3)


def _motion_subspace(joint: pin.JointModel, q0: np.ndarray) -> np.ndarray:
    """A one-DOF joint's motion subspace in its own frame (linear then angular), shape (6,)."""
    data = joint.createData()
    joint.calc(data, q0)
    return np.asarray(data.S, dtype=float).reshape(6)


def _skew(w: np.ndarray) -> np.ndarray:
    """``[w]x`` of a 3-vector, shape (3, 3)."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


class BatchCrba:
    """``pinocchio.crba`` of a free-flyer model of one-DOF joints, batched over configurations.

    Args:
        model: Pinocchio model whose joint 1 is a free flyer and every other joint a revolute
            (bounded or not) or prismatic joint of one degree of freedom, any axis.

    Raises:
        ValueError: another joint (see :meth:`supports`).
    """

    def __init__(self, model: pin.Model):
        if not self.supports(model):
            raise ValueError("BatchCrba: a free flyer then one-DOF revolute or prismatic joints only")
        self.nv = model.nv
        q0 = pin.neutral(model)
        joints = []
        for j in range(2, model.njoints):
            jm = model.joints[j]
            s = _motion_subspace(jm, q0)
            revolute = bool(np.linalg.norm(s[:3]) <= AXIS_TOL)
            placement, body = model.jointPlacements[j], model.inertias[j]
            joints.append(
                _Joint(
                    parent=model.parents[j] - 1, idx_q=jm.idx_q, idx_v=jm.idx_v, nq=jm.nq, revolute=revolute,
                    rotation=np.array(placement.rotation), translation=np.array(placement.translation),
                    axis=s[3:] if revolute else s[:3], mass=float(body.mass), lever=np.array(body.lever),
                    inertia=np.array(body.inertia),
                )
            )  # fmt: skip
        self._joints = joints
        #: Per joint of the list, the indices in the list of its ancestors (the base excluded).
        self._ancestors: list[tuple[int, ...]] = []
        for joint in joints:
            chain, parent = [], joint.parent
            while parent > 0:
                chain.append(parent - 1)
                parent = joints[parent - 1].parent
            self._ancestors.append(tuple(chain))
        base = model.inertias[1]
        self._base = (float(base.mass), np.array(base.lever), np.array(base.inertia))

    @staticmethod
    def supports(model: pin.Model) -> bool:
        """True when joint 1 is a free flyer and every other joint one revolute or prismatic DOF."""
        if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
            return False
        q0 = pin.neutral(model)
        for j in range(2, model.njoints):
            jm = model.joints[j]
            if jm.nv != 1 or jm.nq not in (1, 2) or "Mimic" in jm.shortname():
                return False
            s = _motion_subspace(jm, q0)
            linear, angular = np.linalg.norm(s[:3]), np.linalg.norm(s[3:])
            if not (
                (linear <= AXIS_TOL and abs(angular - 1) <= AXIS_TOL)
                or (angular <= AXIS_TOL and abs(linear - 1) <= AXIS_TOL)
            ):
                return False
        return True

    def __call__(
        self, q_full: np.ndarray, composite: bool = False
    ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray] | None]:
        """Mass matrices and the system's composite, for N configurations at the identity base pose.

        Args:
            q_full: Pinocchio configurations, shape (N, nq); the free flyer's 7 numbers are
                ignored (taken as the identity pose).
            composite: also return the system's composite about its centre of mass.

        Returns:
            ``mass``: joint-space inertia matrices (symmetric, both triangles), shape (N, nv, nv);
            with ``composite``, ``(masses, skew, inertias)``: the system's mass [kg], shape (N,),
            ``[C]x`` of its centre of mass ``C`` [m] in the base frame, shape (N, 3, 3), and its
            rotational inertia about ``C`` [kg m^2], base axes, shape (N, 3, 3); else ``None``.
        """
        q_full = np.atleast_2d(np.asarray(q_full, dtype=float))
        n = len(q_full)
        # states last: a (3, 3, N) rotation times a constant 3x3 is one BLAS product per row
        eye = np.eye(3)[:, :, None]
        base_mass, base_lever, base_inertia = self._base
        rotations, origins = [np.broadcast_to(eye, (3, 3, n))], [np.zeros((3, n))]
        bodies = [
            (
                base_mass,
                np.broadcast_to(base_lever[:, None], (3, n)),
                np.broadcast_to(base_inertia[:, :, None], (3, 3, n)),
            )
        ]
        subspaces = []  # S_j at the base origin, base axes: linear (3, N), angular (3, N)
        for joint in self._joints:
            r_parent, p_parent = rotations[joint.parent], origins[joint.parent]
            r_joint = np.matmul(joint.rotation.T, r_parent)  # r_parent @ rotation, state by state
            p_joint = p_parent + np.einsum("j,ijn->in", joint.translation, r_parent)
            axis = np.einsum("j,ijn->in", joint.axis, r_joint)
            if joint.revolute:
                if joint.nq == 2:
                    cos, sin = q_full[:, joint.idx_q], q_full[:, joint.idx_q + 1]
                else:
                    cos, sin = np.cos(q_full[:, joint.idx_q]), np.sin(q_full[:, joint.idx_q])
                k = _skew(joint.axis)
                r_body = r_joint + sin * np.matmul(k.T, r_joint) + (1.0 - cos) * np.matmul((k @ k).T, r_joint)
                p_body = p_joint
                subspaces.append((_cross(p_joint, axis), axis))
            else:
                r_body = r_joint
                p_body = p_joint + q_full[:, joint.idx_q] * axis
                subspaces.append((axis, np.zeros((3, n))))
            rotations.append(r_body)
            origins.append(p_body)
            com = p_body + np.einsum("j,ijn->in", joint.lever, r_body)
            turned = np.matmul(joint.inertia, r_body)  # r_body @ inertia (symmetric)
            bodies.append((joint.mass, com, np.einsum("ijn,kjn->ikn", turned, r_body)))
        # composites of the subtrees about the base origin, leaves first: m, h = m c, I_O
        tree: list[list[Any]] = [[m, m * c, i + m * _shift(c)] for m, c, i in bodies]
        for b in range(len(self._joints), 0, -1):
            parent = self._joints[b - 1].parent
            for slot in range(3):
                tree[parent][slot] = tree[parent][slot] + tree[b][slot]
        mass = np.zeros((n, self.nv, self.nv))  # states first, as Pinocchio's crba state by state
        m, h, i_o = tree[0]
        mass[:, 0, 0] = mass[:, 1, 1] = mass[:, 2, 2] = m
        for (i, j), sign in _SKEW_ENTRIES.items():  # H_b = [[m I, -[h]x], [[h]x, I_O]]
            entry = sign * h[_SKEW_INDEX[i, j]]  # [h]x[i, j]; [h]x[j, i] = -entry
            mass[:, i, 3 + j] = mass[:, 3 + j, i] = -entry
            mass[:, j, 3 + i] = mass[:, 3 + i, j] = entry
        for i in range(3):
            for j in range(3):
                mass[:, 3 + i, 3 + j] = i_o[i, j]
        forces = []
        for b, joint in enumerate(self._joints, start=1):
            m, h, i_o = tree[b]
            v, w = subspaces[b - 1]
            force = np.concatenate([m * v - _cross(h, w), _cross(h, v) + np.einsum("ijn,jn->in", i_o, w)])
            forces.append(force)
            mass[:, :6, joint.idx_v] = mass[:, joint.idx_v, :6] = force.T
        for b, joint in enumerate(self._joints):  # H_ij = S_i . F_j for i an ancestor of j, or j (else 0)
            force = forces[b]
            for c in (b, *self._ancestors[b]):
                v, w = subspaces[c]
                other = self._joints[c].idx_v
                value = np.einsum("in,in->n", v, force[:3]) + np.einsum("in,in->n", w, force[3:])
                mass[:, other, joint.idx_v] = mass[:, joint.idx_v, other] = value
        if not composite:
            return mass, None
        total = float(sum(m for m, _, _ in bodies))
        centre: np.ndarray = np.sum([m * c for m, c, _ in bodies], axis=0) / total
        inertia_c: np.ndarray = np.sum([i + m * _shift(c - centre) for m, c, i in bodies], axis=0)  # no m |C|^2 loss
        skew = np.zeros((n, 3, 3))
        for (i, j), sign in _SKEW_ENTRIES.items():
            skew[:, i, j], skew[:, j, i] = sign * centre[_SKEW_INDEX[i, j]], -sign * centre[_SKEW_INDEX[i, j]]
        return mass, (np.full(n, total), skew, np.ascontiguousarray(np.moveaxis(inertia_c, 2, 0)))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` of N vector pairs, each (3, N)."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _shift(c: np.ndarray) -> np.ndarray:
    """``|c|^2 I - c c^T`` of N vectors (3, N), shape (3, 3, N): the parallel-axis term per unit mass."""
    out = -c[:, None, :] * c[None, :, :]
    out[0, 0] += c[1] * c[1] + c[2] * c[2] + c[0] * c[0]
    out[1, 1] += c[0] * c[0] + c[2] * c[2] + c[1] * c[1]
    out[2, 2] += c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
    return out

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

The blocks come states last (:class:`CrbaBlocks`, each entry a contiguous row over the states,
which is what the reduced dynamics consume); the system's composite about its own centre of mass
``(M, C, I_C)`` is summed body by body about ``C`` when asked (no cancellation: see
:data:`~.floating_inverse.CANCELLATION_RATIO`). Tested against ``pinocchio.crba`` on the robots of
example-robot-data (``tests/test_batch_crba.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from .floating import BASE_NV
from .floating_dynamics import symmetric_from_upper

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

    def __call__(self, q_full: np.ndarray, exact: bool = False) -> CrbaBlocks:
        """The CRBA's blocks and the system's composite for N configurations at the identity base pose.

        Args:
            q_full: Pinocchio configurations, shape (N, nq); the free flyer's 7 numbers are
                ignored (taken as the identity pose).
            exact: sum the composite about the system's centre of mass body by body (no
                cancellation), rather than reading it from ``H_b`` (see :class:`CrbaBlocks`).

        Returns:
            The :class:`CrbaBlocks`, states last.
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
                subspaces.append((cross3(p_joint, axis), axis))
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
        n_joints = len(self._joints)
        columns = [joint.idx_v - BASE_NV for joint in self._joints]
        h_bm = np.empty((BASE_NV, n_joints, n))
        for b in range(n_joints):  # H_bj = I_tree(j) S_j
            m, h, i_o = tree[b + 1]
            v, w = subspaces[b]
            h_bm[:3, columns[b]] = m * v - cross3(h, w)
            h_bm[3:, columns[b]] = cross3(h, v) + np.einsum("ijn,jn->in", i_o, w)
        h_mm = np.zeros((n_joints, n_joints, n))
        for b in range(n_joints):  # H_ij = S_i . F_j for i an ancestor of j, or j (else 0)
            force = h_bm[:, columns[b]]
            for c in (b, *self._ancestors[b]):
                v, w = subspaces[c]
                value = np.einsum("in,in->n", v, force[:3]) + np.einsum("in,in->n", w, force[3:])
                h_mm[columns[c], columns[b]] = h_mm[columns[b], columns[c]] = value
        total, first_moment, inertia_origin = tree[0]
        centre = first_moment / total
        if exact:  # about C body by body: no m |C|^2 loss
            inertia_centre = np.sum([i + m * _shift(c - centre) for m, c, i in bodies], axis=0)
        else:
            inertia_centre = inertia_origin - total * _shift(centre)
        return CrbaBlocks(h_bm, h_mm, np.full(n, float(total)), first_moment, inertia_origin, centre, inertia_centre)


@dataclass(frozen=True)
class CrbaBlocks:
    """The joint-space inertia matrix of N states in blocks, states last (see :mod:`.batch_crba`).

    ``M = [[H_b, H_bm], [H_bm^T, H_mm]]`` with ``H_b = [[m I, -[h]x], [[h]x, I_O]]`` (base twist
    in base_link axes at its origin first, then the n joint rates).

    Attributes:
        h_bm: ``H_bm`` [kg m, kg m^2 or kg], shape (6, n, N).
        h_mm: ``H_mm`` [SI], both triangles, shape (n, n, N).
        mass: the system's mass [kg], shape (N,).
        first_moment: ``h = m C`` [kg m] in the base frame, shape (3, N).
        inertia_origin: ``I_O``, the rotational inertia about base_link's origin [kg m^2], base
            axes, shape (3, 3, N).
        centre: the system's centre of mass ``C`` [m] in the base frame, shape (3, N).
        inertia_centre: its rotational inertia about ``C`` [kg m^2], base axes, shape (3, 3, N):
            summed about ``C`` (``exact``) or ``I_O - m (|C|^2 I - C C^T)``, which loses about
            ``eps m |C|^2 / lambda_min(I_C)`` relative.
    """

    h_bm: np.ndarray
    h_mm: np.ndarray
    mass: np.ndarray
    first_moment: np.ndarray
    inertia_origin: np.ndarray
    centre: np.ndarray
    inertia_centre: np.ndarray

    @classmethod
    def from_matrices(cls, matrices: np.ndarray, composite: tuple[np.ndarray, ...] | None = None) -> CrbaBlocks:
        """The blocks of Pinocchio's ``crba`` matrices (N, nv, nv; at least the upper triangles).

        Args:
            matrices: the CRBA of every state at the identity base pose.
            composite: ``(mass (N,), centre (N, 3), inertia (N, 3, 3))`` of ``data.Ycrb[1]`` per
                state (no cancellation), else read from ``H_b``.
        """
        full = np.moveaxis(symmetric_from_upper(matrices), 0, -1)  # (nv, nv, N), both triangles
        mass = np.ascontiguousarray(full[0, 0])
        skew = full[3:6, 0:3]  # [h]x
        first_moment = np.stack([skew[2, 1], skew[0, 2], skew[1, 0]])
        inertia_origin = np.ascontiguousarray(full[3:6, 3:6])
        if composite is None:
            centre = first_moment / mass
            inertia_centre = inertia_origin - mass * _shift(centre)
        else:
            mass = np.array(composite[0], dtype=float)
            centre, inertia_centre = composite[1].T.copy(), np.moveaxis(composite[2], 0, -1).copy()
        h_bm, h_mm = np.ascontiguousarray(full[:BASE_NV, BASE_NV:]), np.ascontiguousarray(full[BASE_NV:, BASE_NV:])
        return cls(h_bm, h_mm, mass, first_moment, inertia_origin, centre, inertia_centre)

    def matrices(self) -> np.ndarray:
        """The full joint-space inertia matrices, both triangles, shape (N, nv, nv) (Pinocchio's layout)."""
        n_joints, n = self.h_mm.shape[1:]
        out = np.zeros((BASE_NV + n_joints, BASE_NV + n_joints, n))
        out[0, 0] = out[1, 1] = out[2, 2] = self.mass
        out[3:6, 3:6] = self.inertia_origin
        skew = _skew_stack(self.first_moment)
        out[3:6, 0:3], out[0:3, 3:6] = skew, -skew
        out[:BASE_NV, BASE_NV:] = self.h_bm
        out[BASE_NV:, :BASE_NV] = np.swapaxes(self.h_bm, 0, 1)
        out[BASE_NV:, BASE_NV:] = self.h_mm
        return np.moveaxis(out, -1, 0)


def _skew_stack(c: np.ndarray) -> np.ndarray:
    """``[c]x`` of N vectors (3, N), shape (3, 3, N)."""
    zero = np.zeros_like(c[0])
    return np.array([[zero, -c[2], c[1]], [c[2], zero, -c[0]], [-c[1], c[0], zero]])


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` along the first axis of broadcastable arrays (3, ...): N vector pairs, each (3, N)."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _shift(c: np.ndarray) -> np.ndarray:
    """``|c|^2 I - c c^T`` of N vectors (3, N), shape (3, 3, N): the parallel-axis term per unit mass."""
    out = -c[:, None, :] * c[None, :, :]
    out[0, 0] += c[1] * c[1] + c[2] * c[2] + c[0] * c[0]
    out[1, 1] += c[0] * c[0] + c[2] * c[2] + c[1] * c[1]
    out[2, 2] += c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
    return out

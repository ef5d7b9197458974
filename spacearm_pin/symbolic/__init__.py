"""Symbolic equations of motion (SymPy): the robot's parameters as symbols, ``spacearm derive``.

- :mod:`.symbols`: the canonical names of the joint variables (``q1``, ``qd1``, ``qdd1``) and of a
  robot's parameters (the paper's ``m1 .. I3zz`` for the arm, ``m_<link>`` ... for any other robot),
  with their URDF values.
- :mod:`.derive`: tau = M(q) qdd + C(q, qd) qd + g(q) in closed form, checked against Pinocchio.

SymPy is imported by these modules only, so the rest of the toolkit does not pay its import.
"""

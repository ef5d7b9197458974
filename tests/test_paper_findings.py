"""The README's findings on eqs. (5)-(8), recomputed from the paper's equations re-typed in the test.

Reference: Pinocchio's RNEA, CRBA, ``nonLinearEffects``, ABA and kinetic energy on the arm's
URDF; the paper's side: :mod:`tests.paper_equations` (typed from the paper's text, not from
``spacearm_pin.dynamics.paper``); the energy balance integrated with scipy's DOP853 to 1e-12.
The states are those the README's numbers are defined on (``verify --model paper``: 2000
random states + 16 probes, seed 0; the structural checks on the first 40; the pair split on
the first 400 and the probes): they come from the verifier's state sampler, which only picks
the points. Every number is asserted at the precision the README prints it; then the
verifier's own report is held to the same printed numbers.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from spacearm_pin import load_robot, verify_dynamics
from spacearm_pin.verify.builtin import builtin_model
from spacearm_pin.verify.states import sample_states

from . import paper_equations as eq

ROBOT = load_robot(with_visuals=False)
ARM, DATA = ROBOT.model, ROBOT.model.createData()
#: verify's defaults behind the README's numbers.
SAMPLES, SEED, STRUCTURE_STATES, DETAIL_RANDOM = 2000, 0, 40, 400
#: The energy balance's motions (verify/energy.py's documented excitation): 4 motions of 0.3 s.
MOTIONS, DURATION, ACCELERATION_SCALE = 4, 0.3, 2.0


def _printed(value: float, shown: str) -> bool:
    """``value`` rounds to ``shown`` at the precision ``shown`` is printed with (its digits)."""
    mantissa = shown.lower().split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(shown.lower().split("e")[1]) if "e" in shown.lower() else 0
    return round(value / 10.0**exponent, decimals) == float(mantissa)


def _rnea(q, v, a):
    return np.array([pin.rnea(ARM, DATA, q[i], v[i], a[i]) for i in range(len(q))])


def _crba(q):
    out = []
    for x in q:
        m = pin.crba(ARM, DATA, x)
        out.append(np.triu(m) + np.triu(m, 1).T)
    return np.array(out)


@pytest.fixture(scope="module")
def states():
    return sample_states(ARM, SAMPLES, SEED)


def _pair_coefficient(velocity, q, i, j):
    """Coefficient of qd_i qd_j (0-based) in a velocity torque quadratic in qd, (N, 3)."""
    e_i, e_j = np.zeros_like(q), np.zeros_like(q)
    e_i[:, i], e_j[:, j] = 1.0, 1.0
    if i == j:
        return velocity(q, e_i)
    return velocity(q, e_i + e_j) - velocity(q, e_i) - velocity(q, e_j)


def test_eq7_velocity_error_and_its_three_pairs(states):
    q, v = states.q, states.qd
    zero = np.zeros_like(v)
    paper = eq.quadratic_velocity_eq6_8(q, v) + eq.quartic_velocity_eq7(q, v)
    error = np.max(np.abs(paper - _rnea(q, v, zero)), axis=0)
    assert _printed(error[1], "1.82e3")  # README: velocity part off by up to 1.82·10³ N·m
    assert error[0] < 0.02 and error[2] < 0.004  # eqs. (6), (8): ≤ 0.018 and 0.0039 N·m
    assert _printed(error[0], "0.018") and _printed(error[2], "0.0039")
    detail = np.concatenate([np.arange(DETAIL_RANDOM), np.arange(SAMPLES, len(q))])
    qq, vv = q[detail], v[detail]

    def reference(x, u):
        return _rnea(x, u, np.zeros_like(u))

    found = {}
    for i, j in [(0, 0), (1, 2), (2, 2), (0, 1), (0, 2), (1, 1)]:
        delta = _pair_coefficient(eq.quadratic_velocity_eq6_8, qq, i, j) - _pair_coefficient(reference, qq, i, j)
        found[(i + 1, j + 1)] = float(np.max(np.abs(delta[:, 1] * vv[:, i] * vv[:, j])))
    assert _printed(found[(1, 1)], "805") and _printed(found[(2, 3)], "296") and _printed(found[(3, 3)], "394")
    assert max(found[(1, 2)], found[(1, 3)], found[(2, 2)]) < 1e-9  # the other pairs are right


def test_structural_findings_of_eq7(states):
    """h against nonLinearEffects 797 N·m; forward dynamics off by up to 30.8 rad/s²; energy 5.77 J vs −71.35 J."""
    sub = np.arange(STRUCTURE_STATES)
    q, v = states.q[sub], states.qd[sub]
    h_paper = eq.quadratic_velocity_eq6_8(q, v) + eq.quartic_velocity_eq7(q, v)
    nle = np.array([pin.nonLinearEffects(ARM, DATA, q[i], v[i]) for i in range(len(q))])
    assert _printed(float(np.max(np.abs(h_paper - nle))), "797")
    m_ref, m_paper = _crba(q), eq.mass_matrix_eq6_8(q)
    assert np.max(np.abs(m_paper - m_ref)) < 0.01  # the inertial terms are right, up to the scalar-I reading
    # forward dynamics under verify's documented torques: normal(seed) * max|M| + h
    tau = np.random.default_rng(SEED).normal(size=q.shape) * np.max(np.abs(m_ref), axis=(1, 2))[:, None] + nle
    qdd_paper = np.linalg.solve(m_paper, (tau - h_paper)[..., None])[..., 0]
    aba = np.array([pin.aba(ARM, DATA, q[i], v[i], tau[i]) for i in range(len(q))])
    err = np.linalg.norm(qdd_paper - aba, axis=1)
    assert _printed(float(np.max(err)), "30.8")
    assert any(_printed(float(e), "5.55") for e in err)  # the state worst against its tolerance
    # energy balance of the first motion: work of tau, change of eq. (6)-(8)'s kinetic energy
    alphas = np.random.default_rng(SEED + 1).normal(size=(MOTIONS, 3)) * ACCELERATION_SCALE
    amplitude = np.einsum("nij,nj->ni", m_ref[:MOTIONS], alphas)
    omega = 2 * np.pi / DURATION
    balances = []
    for k in range(MOTIONS):

        def rhs(t, y, k=k):
            qk, vk = y[None, :3], y[None, 3:6]
            tau_k = amplitude[k] * np.sin(omega * t)
            force = tau_k - (eq.quadratic_velocity_eq6_8(qk, vk) + eq.quartic_velocity_eq7(qk, vk))[0]
            return np.concatenate([vk[0], np.linalg.solve(eq.mass_matrix_eq6_8(qk)[0], force), [tau_k @ vk[0]]])

        y0 = np.concatenate([q[k], v[k], [0.0]])
        end = solve_ivp(rhs, (0.0, DURATION), y0, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]

        def kinetic(qq, vv):
            return 0.5 * vv @ eq.mass_matrix_eq6_8(qq[None])[0] @ vv

        balances.append((end[6], kinetic(end[:3], end[3:6]) - kinetic(q[k], v[k])))
    work, change = balances[0]
    assert _printed(work, "5.77") and _printed(change, "-71.35")
    assert all(abs(w - c) > 1.0 for w, c in balances)  # not conserved in any motion


def test_eq5_is_up_to_45_percent_off():
    """README and report.json: eq. (5) as printed is up to 44.9 % off Pinocchio's kinetic energy (500 states)."""
    gen = np.random.default_rng(0)  # the reproduction's states: uniform in the ranges, |qd| <= 2 rad/s
    q = gen.uniform(-np.pi / 2, np.pi / 2, size=(500, 3))
    v = gen.uniform(-2, 2, size=(500, 3))
    reference = np.array([pin.computeKineticEnergy(ARM, DATA, q[i], v[i]) for i in range(len(q))])
    rel = float(np.max(np.abs(eq.kinetic_energy_eq5(q, v) - reference) / reference))
    assert _printed(100 * rel, "44.9") and _printed(100 * rel, "45")
    # and it is eq. (5)'s l2c that does it: with l2 in the link-3 radius the energy is right up to the scalar I
    fixed = eq.kinetic_energy_eq5(q, v) + 0.5 * eq.M3 * v[:, 0] ** 2 * (
        (eq.L1 + eq.L2 * np.cos(q[:, 1]) + eq.L3C * np.cos(q[:, 1] + q[:, 2])) ** 2
        - (eq.L1 + eq.L2C * np.cos(q[:, 1]) + eq.L3C * np.cos(q[:, 1] + q[:, 2])) ** 2
    )
    assert np.max(np.abs(fixed - reference) / reference) < 0.01


def test_the_verifier_prints_the_same_numbers():
    report = verify_dynamics(builtin_model("paper", ROBOT), samples=SAMPLES, seed=SEED)
    j2 = report.joints[1]
    assert _printed(j2.parts["velocity"].max_abs, "1.82e3")
    assert _printed(j2.pairs[(1, 1)], "805") and _printed(j2.pairs[(2, 3)], "296") and _printed(j2.pairs[(3, 3)], "394")
    checks = {c.name: c for c in report.structural}
    assert _printed(checks["bias_vs_nonlinear_effects"].value, "797")
    assert "up to 30.8 [rad/s^2" in checks["forward_dynamics_vs_aba"].detail
    assert _printed(checks["forward_dynamics_vs_aba"].value, "5.55")
    detail = checks["energy_balance"].detail
    assert "motion 1: work of (tau - g) 5.76575 J against a change of kinetic energy -71.3524 J" in detail

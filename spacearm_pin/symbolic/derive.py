"""``spacearm derive``: tau = M(q) qdd + C(q, qd) qd + g(q) of a URDF tree, in closed form (SymPy).

Method (Lagrange, written from the body Jacobians):

- every body's Jacobian column is built in that body's own frame (:mod:`.kinematics`), so a
  column depends only on the joints between its joint and the body, and rotations about one
  axis compose into the sum of their angles (``sin(q2 + q3)``) by construction;
- ``M_ij = sum_e m_e v_ei . v_ej + w_ei^T I_e w_ej`` over the mass elements (links, with those
  fixed to them), in SymPy's polynomial ring with every sine and cosine written in
  ``exp(+-i a)`` (:mod:`.trigring`), so products of sines and cosines are sums as they are made,
  then written in the canonical form of :func:`~.canonical.canonical`: every term a product of
  parameters times ``sin`` or ``cos`` of an integer combination of joint angles, so equal
  expressions have equal terms (no ``simplify()``); with ``numbers`` the URDF's values enter the
  ring as exact fractions (fewer terms: so101, its axes along several directions, in 57 s of CPU);
- the velocity terms from Christoffel symbols of M (derivatives taken in the ring), grouped by
  the rate products ``qd_j qd_k`` (j <= k);
- gravity from the potential ``-sum_e m_e g^T r_e`` of the CoMs in the root frame (in the ring).

Every result is checked against Pinocchio (RNEA) on seeded states before it is returned
(:func:`check_against_pinocchio`); a mismatch is a :class:`DeriveBugError` (exit 3).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import sympy as sp
from sympy.polys.domains import QQ

from ..exceptions import SpacearmError, SpacearmRuntimeError
from ..model.params import read_urdf_params
from .kinematics import Chain, MassElement, tree
from .symbols import ParameterTable, joint_symbols, parameter_table
from .trigring import TrigRing, dot, quadratic

#: Largest number of moving joints ``derive`` accepts (its time grows about 4x per joint:
#: measured 0.6 s for the arm (3), see :func:`estimated_seconds`).
MAX_DERIVE_DOF = 6
#: Seeded states on which every derived expression is checked against Pinocchio.
CHECK_STATES = 12
#: Seed of those states.
CHECK_SEED = 20190107
#: Relative tolerance of that check (to the largest reference torque), and its absolute floor [N m].
CHECK_RTOL, CHECK_ATOL = 1e-9, 1e-9


class DeriveLimitError(SpacearmError):
    """More moving joints than ``derive`` handles.

    Attributes:
        dof: the robot's number of moving joints.
        limit: :data:`MAX_DERIVE_DOF`.
        estimate_s: estimated time [s] it would take.
    """

    def __init__(self, dof: int, limit: int, estimate_s: float):
        self.dof, self.limit, self.estimate_s = dof, limit, estimate_s
        super().__init__(
            f"derive: {dof} moving joints, expected at most {limit} (estimated {estimate_s:.3g} s and expressions "
            "too long to read); use verify's numeric hint, or a sub-chain of the robot"
        )


#: Wall time [s] per term product of the mass matrix (:meth:`~.trigring.TrigRing.products`), the
#: whole derivation and its check over it, measured on the loaded 2-core machine: hextilt_flying_arm_5
#: symbolic 194 s for 5.2e6, so101 with numbers 90 s for 2.8e6, kinova symbolic over 240 s for 6.6e6.
SECONDS_PER_PRODUCT = 4e-5
#: Longest estimated derivation ``derive`` starts [s]; beyond, :class:`DeriveSizeError` (kinova and
#: so100 in symbols, estimated 266 s and 257 s; with ``--numbers`` 37 s and 34 s).
MAX_DERIVE_SECONDS = 240.0


class DeriveSizeError(SpacearmError):
    """A derivation estimated longer than :data:`MAX_DERIVE_SECONDS`, refused before it starts.

    Attributes:
        estimate_s: its estimated time [s].
        limit_s: :data:`MAX_DERIVE_SECONDS`.
        numbers_s: the estimate with ``--numbers`` [s], or ``None`` when it already had them.
    """

    def __init__(self, estimate_s: float, limit_s: float, numbers_s: float | None):
        self.estimate_s, self.limit_s, self.numbers_s = estimate_s, limit_s, numbers_s
        hint = (
            f"use --numbers (estimated {numbers_s:.3g} s), or a sub-chain of the robot"
            if numbers_s is not None
            else "use a sub-chain of the robot, or verify's numeric hint"
        )
        super().__init__(
            f"derive: estimated {estimate_s:.3g} s (joint axes along several directions make long products), "
            f"expected at most MAX_DERIVE_SECONDS = {limit_s:.3g} s; {hint}"
        )


class DeriveBugError(SpacearmRuntimeError):
    """A derived expression disagrees with Pinocchio: a bug of ``derive``, never printed.

    Attributes:
        joint: the joint (1-based) that disagrees.
        error: the largest absolute difference [N m or N].
    """

    def __init__(self, joint: int, error: float, state: str):
        self.joint, self.error = joint, error
        super().__init__(
            f"derive: internal error (a bug, please report it): the derived equation of joint {joint} differs "
            f"from Pinocchio by {error:.3g} at {state}; nothing was written"
        )


def estimated_seconds(dof: int) -> float:
    """Rough time [s] of a symbolic derivation of ``dof`` joints (measured on the arm, x4 per joint)."""
    return 0.6 * 4.0 ** (dof - 3)


@dataclass(frozen=True)
class SymbolicDynamics:
    """tau = M(q) qdd + C(q, qd) qd + g(q), each entry a SymPy expression.

    Attributes:
        q, qd, qdd: joint symbols (:func:`~.symbols.joint_symbols`), Pinocchio's order.
        M: mass matrix (n, n), symmetric, in q and the parameters.
        velocity: per joint i, ``{(j, k): coefficient}`` of ``qd_j qd_k`` (0-based, j <= k).
        gravity: per joint, g_i(q) [N m or N].
        parameters: parameter name -> URDF value (empty with numbers substituted).
        symbols: parameter name -> symbol.
        joint_names: the URDF's moving joint names, Pinocchio's order.
        arm: True for the paper's arm (the paper's notation when printed).
        robot_name: the URDF's robot name.
        gravity_vector: gravity [m/s^2] in the root frame, shape (3,).
        base: ``fixed`` or ``floating`` (then M is H*(q), the velocity terms c*, gravity zero).
        definitions: named intermediates ``(symbol, expression)`` in order, each in the parameters,
            ``q`` and earlier symbols, which M and the velocity terms may use (the floating base's
            momenta and inverse inertia, :mod:`.floating`); empty for a fixed base.
    """

    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    qdd: tuple[sp.Symbol, ...]
    M: sp.Matrix
    velocity: tuple[dict[tuple[int, int], sp.Expr], ...]
    gravity: tuple[sp.Expr, ...]
    parameters: dict[str, float]
    symbols: dict[str, sp.Symbol]
    joint_names: tuple[str, ...]
    arm: bool
    robot_name: str
    gravity_vector: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base: str = "fixed"
    values: dict[str, float] = field(default_factory=dict)
    definitions: tuple[tuple[sp.Symbol, sp.Expr], ...] = ()

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.q)

    @property
    def tau(self) -> tuple[sp.Expr, ...]:
        """tau_i = sum_j M_ij qdd_j + sum_{j<=k} h_ijk qd_j qd_k + g_i, one expression per joint."""
        return tuple(
            sum((self.M[i, j] * self.qdd[j] for j in range(self.n)), sp.Integer(0))
            + sum((c * self.qd[j] * self.qd[k] for (j, k), c in self.velocity[i].items()), sp.Integer(0))
            + self.gravity[i]
            for i in range(self.n)
        )

    def numeric(self) -> SymbolicDynamics:
        """The same equations with the URDF's values substituted (Floats)."""
        subs = {self.symbols[name]: sp.Float(value, 17) for name, value in self.values.items() if name in self.symbols}
        return replace(
            self,
            M=self.M.xreplace(subs).applyfunc(sp.expand),
            velocity=tuple({key: sp.expand(c.xreplace(subs)) for key, c in row.items()} for row in self.velocity),
            gravity=tuple(sp.expand(g.xreplace(subs)) for g in self.gravity),
            parameters={},
            symbols={},
            definitions=tuple((symbol, sp.expand(expr.xreplace(subs))) for symbol, expr in self.definitions),
        )


@dataclass(frozen=True)
class RingMatrix:
    """A symmetric matrix of :class:`~.trigring.TrigRing` elements (upper triangle), and its ring."""

    ring: TrigRing
    entries: dict[tuple[int, int], object]

    def __getitem__(self, index: tuple[int, int]) -> object:
        i, j = index
        return self.entries[(min(i, j), max(i, j))]


def ring_mass_matrix(ring: TrigRing, elements: list[MassElement], n: int) -> RingMatrix:
    """The fixed-base mass matrix M(q) (n, n) as ring elements, from the body-frame Jacobian columns."""
    entries = {(i, j): ring.ring.zero for i in range(n) for j in range(i, n)}
    for element in elements:
        columns = ring.columns(element, n)
        mass = ring.element(element.mass)
        inertia = ring.matrix(element.inertia)
        for i in range(n):
            ci = columns[i]
            if ci is None:
                continue
            for j in range(i, n):
                cj = columns[j]
                if cj is None:
                    continue
                entries[(i, j)] += ring.reduce(mass * dot(ci[0], cj[0]) + quadratic(ci[1], inertia, cj[1]))
    return RingMatrix(ring, entries)  # type: ignore[arg-type]


def mass_matrix(chain: Chain, elements: list[MassElement], n: int, ring: RingMatrix | None = None) -> sp.Matrix:
    """The fixed-base mass matrix M(q) (n, n) in canonical form, from the body-frame Jacobian columns.

    The products are taken in the polynomial ring of :class:`~.trigring.TrigRing` (``ring``: the
    matrix already there, else made from ``chain`` and ``elements``), each entry then made canonical.
    """
    ring = ring_mass_matrix(TrigRing(chain, elements), elements, n) if ring is None else ring
    out = sp.zeros(n, n)
    for (i, j), entry in ring.entries.items():
        out[i, j] = out[j, i] = ring.ring.canonical(entry)  # type: ignore[arg-type]
    return out


def _floating(  # type: ignore[no-untyped-def]
    robot, params, table, chain, elements, mass, joints, order, numbers, check, satellite
) -> SymbolicDynamics:
    """``derive --base floating``: H*(q) and c*(q, qd) (:mod:`.floating`), checked against the reduced dynamics."""
    from .floating import check_against_reduced, reduced_terms
    from .kinematics import tree
    from .symbols import satellite_parameters

    q, qd, qdd = joints
    sat = robot.satellite if satellite is None else satellite
    sat_values, m0, c0, inertia0 = satellite_parameters(sat)
    _, base_elements = tree(params, order, table, base=True)
    h_star, velocity, definitions = reduced_terms(chain, elements, base_elements, (m0, c0, inertia0), mass, q)
    values = {**sat_values, **table.values}
    own = sp.Matrix([m0, *c0, *inertia0]).free_symbols
    symbols = {**{str(symbol): symbol for symbol in sorted(own, key=str)}, **table.symbols}
    symbols = {name: symbols[name] for name in values}
    n = len(q)
    result = SymbolicDynamics(
        q=q, qd=qd, qdd=qdd, M=h_star, velocity=velocity, gravity=tuple(sp.Integer(0) for _ in range(n)),
        parameters=dict(values), symbols=symbols, joint_names=tuple(order), arm=table.arm,
        robot_name=params.name, base="floating", values=dict(values), definitions=definitions,
    )  # fmt: skip
    if numbers:
        result = _chopped(result.numeric())
    if check:
        check_against_reduced(result, robot, CHECK_STATES, CHECK_SEED, CHECK_RTOL, CHECK_ATOL)
    return result


def derive(
    robot: object,
    *,
    base: str = "fixed",
    gravity: tuple[float, float, float] | np.ndarray | None = None,
    numbers: bool = False,
    satellite: object | None = None,
    check: bool = True,
) -> SymbolicDynamics:
    """Derive tau = M(q) qdd + C(q, qd) qd + g(q) of a robot, in its parameters' symbols.

    Args:
        robot: a loaded :class:`~spacearm_pin.model.robot.Robot` (its joint order is Pinocchio's).
        base: ``fixed`` (the root link welded to the world) or ``floating`` (a
            :class:`~spacearm_pin.model.floating.FloatingRobot` on its free satellite: H*(q), c*(q, qd)
            of :mod:`.floating`, at most :data:`~.floating.MAX_FLOATING_DOF` joints).
        gravity: gravity [m/s^2] in the root frame, shape (3,); ``None`` is zero (micro-gravity).
        numbers: substitute the URDF's values before deriving (faster on large robots).
        satellite: the satellite parameters for ``base="floating"`` (default ``robot.satellite``).
        check: check against Pinocchio on seeded states (on by default; a mismatch is a bug).

    Raises:
        DeriveLimitError: more than :data:`MAX_DERIVE_DOF` moving joints.
        DeriveSizeError: a fixed base estimated beyond :data:`MAX_DERIVE_SECONDS` (sized before it starts).
        FloatingLimitError: ``floating`` with more than :data:`~.floating.MAX_FLOATING_DOF` joints.
        DeriveBugError: the result disagrees with Pinocchio (or, floating, with the reduced dynamics).
    """
    if base not in ("fixed", "floating"):
        raise SpacearmError(f"derive: base {base!r}: expected 'fixed' or 'floating'")
    order = [str(name) for name in robot.joint_names]  # type: ignore[attr-defined]
    n = len(order)
    if base == "floating":
        from .floating import MAX_FLOATING_DOF, FloatingLimitError

        if n > MAX_FLOATING_DOF:
            raise FloatingLimitError(n)
        if not hasattr(robot, "satellite"):
            raise SpacearmError(
                "derive: base 'floating' needs the robot on its satellite "
                f"(spacearm_pin.model.floating.load_floating_robot), got a {type(robot).__name__}"
            )
    if n > MAX_DERIVE_DOF:
        raise DeriveLimitError(n, MAX_DERIVE_DOF, estimated_seconds(n))
    params = read_urdf_params(robot.path)  # type: ignore[attr-defined]
    # with numbers (fixed base) the values enter the ring as exact fractions; the floating base needs M in symbols
    table = parameter_table(params, floating_links=base == "floating")
    q, qd, qdd = joint_symbols(n)
    joints, elements = tree(params, order, table)
    chain = Chain(joints, q)
    g = np.zeros(3) if gravity is None else np.asarray(gravity, dtype=float).reshape(3)
    gvec = sp.Matrix([_exact_or_float(v) for v in g])
    numeric = numbers and base == "fixed"
    values = {table.symbols[name]: value for name, value in table.values.items()} if numeric else None
    ring = TrigRing(chain, elements, tuple(gvec), values)
    if base == "fixed":
        _size_check(ring, chain, elements, table, n, numeric)
    in_ring = ring_mass_matrix(ring, elements, n)
    mass = mass_matrix(chain, elements, n, in_ring)
    if base == "floating":
        return _floating(robot, params, table, chain, elements, mass, (q, qd, qdd), order, numbers, check, satellite)
    velocity = _velocity_terms(in_ring, q)
    energy = ring.ring.zero
    if np.any(g != 0.0):
        gring = ring.vector(gvec)
        for element in elements:
            position = ring.world_position(element.body, ring.vector(element.com))
            energy -= ring.reduce(ring.element(element.mass) * dot(gring, position))
    grav = tuple(ring.canonical(ring.diff(energy, i)) for i in range(n))
    result = SymbolicDynamics(
        q=q, qd=qd, qdd=qdd, M=mass, velocity=velocity, gravity=grav,
        parameters=dict(table.values), symbols=dict(table.symbols), joint_names=tuple(order), arm=table.arm,
        robot_name=params.name, gravity_vector=(float(g[0]), float(g[1]), float(g[2])),
        values=dict(table.values),
    )  # fmt: skip
    if numbers:  # the ring had the values already: M, the velocity terms and gravity are expanded in numbers
        result = _chopped(replace(result, parameters={}, symbols={}), expand=False)
    if check:
        check_against_pinocchio(result, robot)
    return result


def estimated_ring_seconds(ring: TrigRing, elements: list[MassElement], n: int) -> float:
    """Estimated time [s] of a derivation from the work of its mass matrix (:data:`SECONDS_PER_PRODUCT`)."""
    return SECONDS_PER_PRODUCT * ring.products(elements, n)


def _size_check(
    ring: TrigRing, chain: Chain, elements: list[MassElement], table: ParameterTable, n: int, numeric: bool
) -> None:
    """Raise :class:`DeriveSizeError` when the derivation is estimated beyond :data:`MAX_DERIVE_SECONDS`."""
    estimate = estimated_ring_seconds(ring, elements, n)
    if estimate <= MAX_DERIVE_SECONDS:
        return
    numbers_s = None
    if not numeric:
        values = {table.symbols[name]: value for name, value in table.values.items()}
        numbers_s = estimated_ring_seconds(TrigRing(chain, elements, values=values), elements, n)
    raise DeriveSizeError(estimate, MAX_DERIVE_SECONDS, numbers_s)


def _exact_or_float(value: float) -> sp.Expr:
    return sp.Integer(int(value)) if float(value).is_integer() else sp.Float(value, 17)


def _velocity_terms(mass: RingMatrix, q: tuple[sp.Symbol, ...]) -> tuple[dict[tuple[int, int], sp.Expr], ...]:
    """Per joint i, the coefficient of qd_j qd_k (j <= k) from the Christoffel symbols of M (in its ring)."""
    n = len(q)
    ring = mass.ring
    dm = {(i, j, k): ring.diff(mass[i, j], k) for i in range(n) for j in range(i, n) for k in range(n)}

    def d(i: int, j: int, k: int) -> object:
        return dm[(min(i, j), max(i, j), k)]

    half = QQ(1, 2)
    rows = []
    for i in range(n):
        row: dict[tuple[int, int], sp.Expr] = {}
        for j in range(n):
            for k in range(j, n):
                gamma = d(i, j, k) - d(j, k, i) * half  # type: ignore[operator]
                if k != j:
                    gamma += d(i, k, j) - d(k, j, i) * half  # type: ignore[operator]
                coefficient = ring.canonical(gamma)
                if coefficient != 0:
                    row[(j, k)] = coefficient
        rows.append(row)
    return tuple(rows)


#: Float coefficients below this fraction of an expression's largest are rounding residue (--numbers).
CHOP_RELATIVE = 1e-13


def _chop(expr: sp.Expr, expand: bool = True) -> sp.Expr:
    terms = sp.Add.make_args(sp.expand(expr) if expand else expr)
    coefficients = [abs(float(t.as_coeff_Mul()[0])) for t in terms]
    if not coefficients:
        return expr
    floor = CHOP_RELATIVE * max(coefficients)
    return sp.Add(*[t for t, c in zip(terms, coefficients, strict=True) if c > floor])


def _chopped(result: SymbolicDynamics, expand: bool = True) -> SymbolicDynamics:
    """Rounding residue dropped (:data:`CHOP_RELATIVE`); ``expand=False``: the expressions are sums already."""
    return replace(
        result,
        M=result.M.applyfunc(lambda e: _chop(e, expand)),
        velocity=tuple({key: _chop(c, expand) for key, c in row.items()} for row in result.velocity),
        gravity=tuple(_chop(g, expand) for g in result.gravity),
        parameters={},
        symbols={},
        definitions=tuple((symbol, _chop(expr, expand)) for symbol, expr in result.definitions),
    )


def check_against_pinocchio(result: SymbolicDynamics, robot: object) -> None:
    """Evaluate the equations on seeded states and compare with Pinocchio's RNEA.

    Raises:
        DeriveBugError: a joint differs by more than ``CHECK_RTOL`` of the largest torque + ``CHECK_ATOL``.
    """
    import pinocchio as pin

    from ..model.batch import configuration_from_angles

    model = robot.model  # type: ignore[attr-defined]
    model = model.copy()
    model.gravity = pin.Motion(np.concatenate([np.asarray(result.gravity_vector), np.zeros(3)]))
    data = model.createData()
    rng = np.random.default_rng(CHECK_SEED)
    n = result.n
    states = rng.uniform(-2.0, 2.0, size=(3, CHECK_STATES, n))
    function = lambdified(result)
    mine = function(states[0], states[1], states[2])
    for s in range(CHECK_STATES):
        config = configuration_from_angles(model, states[0][s : s + 1])[0]
        ref = pin.rnea(model, data, config, states[1][s], states[2][s])
        scale = max(float(np.max(np.abs(ref))), 1.0)
        error = np.abs(mine[s] - ref)
        bad = np.flatnonzero(~(error <= CHECK_RTOL * scale + CHECK_ATOL))
        if bad.size:
            j = int(bad[0])
            state = f"q={states[0][s].round(4).tolist()}, qd={states[1][s].round(4).tolist()}, seed {CHECK_SEED}"
            raise DeriveBugError(j + 1, float(error[j]), state)


def lambdified(result: SymbolicDynamics):
    """A numpy function ``tau(q, qd, qdd)`` on arrays (N, n) -> (N, n), parameters at their URDF values.

    With named intermediates (a floating base) it is the ``python`` format's own function, so the
    check before writing also checks that code.
    """
    subs = {
        result.symbols[name]: sp.Float(value, 17) for name, value in result.values.items() if name in result.symbols
    }
    if result.definitions:  # the intermediates in order: the generated python module itself, compiled once
        from .codegen import to_python

        namespace: dict[str, object] = {}
        exec(compile(to_python(result), f"<derive {result.robot_name}>", "exec"), namespace)  # derive wrote it
        return namespace["tau"]
    exprs = [t.xreplace(subs) for t in result.tau]
    args = [*result.q, *result.qd, *result.qdd]
    raw = sp.lambdify(args, exprs, modules="numpy", cse=True)
    n = result.n

    def function(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        cols = [q[:, i] for i in range(n)] + [qd[:, i] for i in range(n)] + [qdd[:, i] for i in range(n)]
        values = raw(*cols)
        return np.stack([np.broadcast_to(np.asarray(v, dtype=float), (q.shape[0],)) for v in values], axis=1)

    return function

"""Default tolerances shared by the command line and the library (a light module, cheap to import)."""

#: Default relative tolerance of the dynamics comparison (of each joint's torque scale).
DEFAULT_RTOL = 1e-8
#: Absolute tolerance [N m or N] added to the relative one (for joints with tiny torques).
DEFAULT_ATOL = 1e-9
#: Default relative and absolute tolerances of the simulations' ``solve_ivp``.
SIM_RTOL, SIM_ATOL = 1e-9, 1e-11
#: Default tolerances of the floating-base simulation (tighter: the momentum must stay at zero to 1e-9).
FLOATING_RTOL, FLOATING_ATOL = 1e-10, 1e-12


def max_jobs() -> int:
    """Largest accepted ``--jobs`` value: 4 threads per core of this machine.

    Pinocchio's thread pool allocates per thread; tens of thousands crash it.
    """
    import os

    return 4 * (os.cpu_count() or 1)

"""``--model`` in the user's own formats: SymPy (``file.py:NAME``), LaTeX (``eqs.tex``), Octave (``tau.m``).

:func:`model_in_user_format` is the loader's first step (:func:`~.loader.model_from_spec`): it
returns a model for the three formats, and for ``MODULE:FUNCTION`` / ``file.py:FUNCTION`` (the
module imported once, so the function is the loader's as before); ``None`` for everything else
(built-in names, modules of named parts: the loader's).

* ``*.tex`` -> :func:`~.latex_model.latex_model` (with ``--symbols``);
* ``*.m`` -> :class:`~.octave_model.OctaveModel`;
* ``MODULE:NAME`` / ``file.py:NAME`` where ``NAME`` is a SymPy matrix, a list of SymPy
  expressions, or a function of no arguments (returning one) -> :class:`~.sympy_model.SymbolicModel`.
"""

from __future__ import annotations

from typing import Any

from ..exceptions import SpacearmError
from .models import DynamicsModel


class SymbolsOptionError(SpacearmError):
    """``--symbols`` given with a model that is not LaTeX.

    Attributes:
        spec: the ``--model`` value.
    """

    def __init__(self, spec: str):
        self.spec = spec
        super().__init__(f"--symbols applies to a LaTeX model (--model FILE.tex), not to --model {spec}")


def model_in_user_format(
    spec: str, robot: Any, symbols: str | None = None, satellite: Any = None
) -> DynamicsModel | None:
    """The model for a SymPy, LaTeX or Octave ``--model``, or ``None`` when ``spec`` is none of them.

    Args:
        spec: the ``--model`` value.
        robot: the robot it is checked on (:class:`~spacearm_pin.model.robot.Robot`).
        symbols: the ``--symbols`` TOML map (LaTeX models only).
        satellite: the free satellite's parameters (``--base floating``; ``None``: base fixed).

    Raises:
        SymbolsOptionError: ``symbols`` with a model that is not LaTeX.
        LatexModelError, OctaveModelError, SymbolicModelError, ModelSpecError: the model's file
            or object cannot be used (one line each).
    """
    lowered = spec.lower()
    if lowered.endswith(".tex"):
        from .latex_model import latex_model

        return latex_model(spec, robot, symbols, satellite)
    if symbols is not None:
        raise SymbolsOptionError(spec)
    if lowered.endswith(".m"):
        from .octave_model import OctaveModel

        model = OctaveModel(spec, int(robot.model.nv))
        model.start()  # a script, a parse error, too few arguments: one line before any work
        return model
    target, sep, attr = spec.rpartition(":")
    if not sep or not target or not attr:
        return None
    from .loader import ModelSpecError, import_target
    from .sympy_model import is_sympy_object, sympy_model_from_spec, takes_no_arguments

    # imported once: a file's import may change the working folder (the loader's rules, kept here)
    value = getattr(import_target(spec, target), attr, None)
    if value is None:
        raise ModelSpecError(spec, f"{target} has no attribute {attr!r}")
    if is_sympy_object(value) or (callable(value) and takes_no_arguments(value)):
        return sympy_model_from_spec(spec, value, robot, satellite)
    if not callable(value):
        raise ModelSpecError(
            spec, f"{target}.{attr} is not callable (expected a function tau(q, qd, qdd), or a SymPy Matrix or list)"
        )
    nv = int(robot.model.nv)
    if getattr(value, "batched", False):
        return DynamicsModel(spec, nv, tau_batch=value)
    return DynamicsModel(spec, nv, tau=value)

"""Loading a user's model from ``--model``: ``MODULE:FUNCTION``, ``FILE.py:FUNCTION`` or ``FILE.py``.

* ``MODULE:FUNCTION`` / ``path/to/file.py:FUNCTION``: a function ``f(q, qd, qdd) -> tau`` called
  per state on arrays of shape (nv,); with an attribute ``batched = True`` it is called once on
  arrays of shape (N, nv) instead. A module is looked up on ``sys.path`` and in the current
  folder.
* ``eqs.tex`` (LaTeX, with ``--symbols``), ``tau.m`` (GNU Octave), ``file.py:NAME`` with ``NAME`` a SymPy
  matrix or list of expressions: :mod:`.formats` (given the robot).
* ``path/to/file.py`` or ``MODULE:`` alone: a module exposing the model by name (per state):
  ``tau(q, qd, qdd)`` (or ``inverse_dynamics``); or ``mass_matrix(q)`` (or ``M``) with
  ``bias(q, qd)`` (or ``h``) = C qd + g, or with ``coriolis(q, qd)`` (or ``C``) and
  ``gravity(q)`` (or ``g``; zero when absent).

Exceptions of any kind raised while importing (``SystemExit`` included) are one-line errors.
"""

from __future__ import annotations

import difflib
import importlib
import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

from ..exceptions import SpacearmError
from .models import DynamicsModel, describe_exception

#: Names a module may use for each part of a model given by ``--model FILE.py``.
MODULE_NAMES = {
    "tau": ("tau", "inverse_dynamics"),
    "mass_matrix": ("mass_matrix", "M"),
    "bias": ("bias", "h"),
    "coriolis": ("coriolis", "C"),
    "gravity": ("gravity", "g"),
}


class ModelSpecError(SpacearmError):
    """A ``--model`` value that does not name a usable function.

    Attributes:
        spec: the value given.
        reason: what is wrong.
    """

    def __init__(self, spec: str, reason: str):
        self.spec = spec
        self.reason = reason
        super().__init__(f"--model {spec}: {reason}")


def unknown_model_message(spec: str, builtins: tuple[str, ...]) -> str:
    """The reason for a ``--model`` value that is neither built-in nor a module or file."""
    close = difflib.get_close_matches(spec.replace("_", "-").lower(), builtins, n=1, cutoff=0.5)
    hint = f"; did you mean {close[0]}? " if close else ". "
    return (
        f"not a built-in model ({', '.join(builtins)}){hint}For your own model give MODULE:FUNCTION, "
        "path/to/file.py:FUNCTION or path/to/file.py"
    )


def _import(spec: str, target: str) -> ModuleType:
    if target.endswith(".py") or "/" in target or "\\" in target:
        path = Path(target)
        if not path.is_file():
            from ..atomic import input_problem

            problem = input_problem(target) or "file not found"  # a folder or a FIFO is no missing file
            raise ModelSpecError(spec, f"file {target}: {problem}" if path.exists() else f"file {target} not found")
        name = f"spacearm_user_{path.stem}"
        module_spec = importlib.util.spec_from_file_location(name, path)
        if module_spec is None or module_spec.loader is None:
            raise ModelSpecError(spec, f"cannot import {target}")
        module = importlib.util.module_from_spec(module_spec)
        sys.modules[name] = module
        try:
            module_spec.loader.exec_module(module)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # SystemExit at import must not end verify
            sys.modules.pop(name, None)
            raise ModelSpecError(spec, f"importing {target} {describe_exception(exc)}") from None
        return module
    cwd = os.getcwd()
    added = cwd not in sys.path and "" not in sys.path
    if added:
        sys.path.insert(0, cwd)
    try:
        return importlib.import_module(target)
    except KeyboardInterrupt:
        raise
    except BaseException as exc:
        detail = describe_exception(exc).removeprefix("raised ")
        raise ModelSpecError(spec, f"cannot import module {target} ({detail})") from None
    finally:
        if added and cwd in sys.path:
            sys.path.remove(cwd)


#: Imports the module or file of a spec (also used by :mod:`.formats`).
import_target = _import


def load_function(spec: str) -> Any:
    """Import the callable named by ``MODULE:FUNCTION`` or ``FILE.py:FUNCTION``.

    Raises:
        ModelSpecError: malformed spec, unimportable module or file, missing or non-callable
            attribute.
    """
    target, sep, attr = spec.rpartition(":")
    if not sep or not target or not attr:
        raise ModelSpecError(spec, "expected MODULE:FUNCTION or path/to/file.py:FUNCTION")
    module = _import(spec, target)
    fn = getattr(module, attr, None)
    if fn is None:
        raise ModelSpecError(spec, f"{target} has no attribute {attr!r}")
    if not callable(fn):
        raise ModelSpecError(spec, f"{target}.{attr} is not callable")
    return fn


def module_attribute(spec: str, names: tuple[str, ...]) -> Any:
    """The first callable of ``names`` in the module or file a model spec names (``None``: none of them).

    Args:
        spec: ``FILE.py``, ``FILE.py:FUNCTION``, ``MODULE:FUNCTION`` or ``MODULE:`` (already imported
            once by the model: the import is cached).
        names: attribute names, in order of preference.
    """
    target = spec.rpartition(":")[0] if ":" in spec else spec
    if not target or target.lower().endswith((".tex", ".m")):
        return None
    module = _import(spec, target)
    for name in names:
        value = getattr(module, name, None)
        if callable(value):
            return value
    return None


def _named(module: ModuleType, spec: str, part: str) -> Any:
    for name in MODULE_NAMES[part]:
        value = getattr(module, name, None)
        if value is not None:
            if not callable(value):
                raise ModelSpecError(spec, f"{name} is not callable")
            return value
    return None


def model_from_module(spec: str, nv: int) -> DynamicsModel:
    """A :class:`DynamicsModel` from a module exposing the names of :data:`MODULE_NAMES`."""
    module = _import(spec, spec.removesuffix(":"))
    parts = {part: _named(module, spec, part) for part in MODULE_NAMES}
    if parts["tau"] is not None:
        fn = parts["tau"]
        batched = getattr(fn, "batched", False)
        return DynamicsModel(spec, nv, tau=None if batched else fn, tau_batch=fn if batched else None)
    if parts["mass_matrix"] is None or (parts["bias"] is None and parts["coriolis"] is None):
        raise ModelSpecError(
            spec,
            "expected tau(q, qd, qdd), or mass_matrix(q) (or M) with bias(q, qd) (or h), or with coriolis(q, qd) "
            "(or C) and gravity(q) (or g)",
        )
    return DynamicsModel(
        spec,
        nv,
        mass_matrix=parts["mass_matrix"],
        bias=parts["bias"],
        coriolis=parts["coriolis"],
        gravity=parts["gravity"],
    )


def model_from_spec(
    spec: str,
    nv: int,
    builtins: tuple[str, ...] = (),
    *,
    robot: Any = None,
    symbols: str | None = None,
    satellite: Any = None,
) -> DynamicsModel:
    """A :class:`DynamicsModel` for a user model named by ``spec`` (see the module docstring).

    Args:
        spec: the ``--model`` value.
        nv: number of degrees of freedom.
        builtins: the built-in models' names (for the message of an unknown plain name).
        robot: the robot, needed by the SymPy, LaTeX and Octave formats (:mod:`.formats`; ``None``:
            Python models only).
        symbols: ``--symbols`` (LaTeX models).
        satellite: the free satellite's parameters (``--base floating``), whose symbols (``m0``,
            ``c0x``, ``I0xx``, ...) a SymPy or LaTeX model may use; ``None`` with the base fixed.

    Raises:
        ModelSpecError: names the problem; an unknown plain name lists the built-in models and
            suggests the closest.
    """
    if robot is not None:
        from .formats import model_in_user_format

        model = model_in_user_format(spec, robot, symbols, satellite)
        if model is not None:
            return model
    sep = spec.rpartition(":")[1]
    if spec.endswith(".py") or spec.endswith(":"):
        return model_from_module(spec, nv)
    if not sep:
        if Path(f"{spec}.py").is_file():
            reason = f"{spec}.py is here: give --model {spec}:FUNCTION, or --model {spec}.py (a module of named parts)"
            raise ModelSpecError(spec, reason)
        if builtins:
            raise ModelSpecError(spec, unknown_model_message(spec, builtins))
        raise ModelSpecError(spec, "expected MODULE:FUNCTION or path/to/file.py:FUNCTION")
    fn = load_function(spec)
    if getattr(fn, "batched", False):
        return DynamicsModel(spec, nv, tau_batch=fn)
    return DynamicsModel(spec, nv, tau=fn)

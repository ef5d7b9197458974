"""Loading a user's model from ``MODULE:FUNCTION`` or ``path/to/file.py:FUNCTION``.

The function is called per state as ``f(q, v, a) -> tau`` (arrays of shape (nv,)). If it has
an attribute ``batched = True`` it is called once on arrays of shape (N, nv) instead.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path

from ..exceptions import SpacearmError
from .models import DynamicsModel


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


def load_function(spec: str):
    """Import the callable named by ``MODULE:FUNCTION`` or ``FILE.py:FUNCTION``.

    Raises:
        ModelSpecError: malformed spec, unimportable module or file, missing or non-callable
            attribute.
    """
    target, sep, attr = spec.rpartition(":")
    if not sep or not target or not attr:
        raise ModelSpecError(spec, "expected MODULE:FUNCTION or path/to/file.py:FUNCTION")
    if target.endswith(".py") or "/" in target or "\\" in target:
        path = Path(target)
        if not path.is_file():
            raise ModelSpecError(spec, f"file {target} not found")
        name = f"spacearm_user_{path.stem}"
        module_spec = importlib.util.spec_from_file_location(name, path)
        if module_spec is None or module_spec.loader is None:
            raise ModelSpecError(spec, f"cannot import {target}")
        module = importlib.util.module_from_spec(module_spec)
        sys.modules[name] = module
        try:
            module_spec.loader.exec_module(module)
        except Exception as exc:
            raise ModelSpecError(spec, f"importing {target} raised {type(exc).__name__}: {exc}") from None
    else:
        try:
            module = importlib.import_module(target)
        except Exception as exc:
            raise ModelSpecError(spec, f"cannot import module {target} ({type(exc).__name__}: {exc})") from None
    fn = getattr(module, attr, None)
    if fn is None:
        raise ModelSpecError(spec, f"{target} has no attribute {attr!r}")
    if not callable(fn):
        raise ModelSpecError(spec, f"{target}.{attr} is not callable")
    return fn


def model_from_spec(spec: str, nv: int) -> DynamicsModel:
    """A :class:`DynamicsModel` for a user function named by ``spec``."""
    fn = load_function(spec)
    if getattr(fn, "batched", False):
        return DynamicsModel(spec, nv, tau_batch=fn)
    return DynamicsModel(spec, nv, tau=fn)

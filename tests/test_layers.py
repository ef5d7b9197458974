"""The package's layers: data flows one way, model -> dynamics -> verify, model -> motion -> viewer.

Every import of every module (top-level and inside functions) is read from the source with
``ast``; a module may import only from its own layer and the layers below it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import spacearm_pin

PACKAGE = Path(spacearm_pin.__file__).parent
#: Modules every layer may use: errors, constants, safe output, one-line text, signals,
#: size and finiteness checks, lazy exports, progress on stderr.
FOUNDATION = {"exceptions", "constants", "atomic", "csv_table", "text", "interrupts", "finite", "_lazy", "progress"}
#: Layer (first component below spacearm_pin) -> the layers it may import from.
ALLOWED = {
    "model": {"model"},
    "dynamics": {"model", "dynamics"},
    "symbolic": {"model", "dynamics", "symbolic"},
    "motion": {"model", "motion"},
    "verify": {"model", "dynamics", "symbolic", "verify"},
    "viewer": {"model", "motion", "viewer"},
    "plots": {"model", "motion", "plots"},
    "testing": {"model", "dynamics", "symbolic", "verify", "testing"},
    "sweep": {"model", "dynamics", "symbolic", "verify", "motion", "sweep"},
    "reproduce": {"model", "dynamics", "symbolic", "verify", "motion", "viewer", "plots", "sweep", "reproduce"},
    "cli": {"model", "dynamics", "symbolic", "verify", "motion", "viewer", "plots", "sweep", "reproduce", "cli"},
    "__main__": {"cli"},
}


def _layer(module: str) -> str:
    return module.split(".")[0]


def _imports(path: Path, root: Path) -> list[tuple[int, str]]:
    """(line, imported module relative to the package) for every internal import of a file."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    package = parts[:-1]
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                target = [*base, *(node.module.split(".") if node.module else [])]
                if target:
                    found.append((node.lineno, ".".join(target)))
                else:  # "from . import x" at the top: x are modules
                    found += [(node.lineno, alias.name) for alias in node.names]
            elif node.module and node.module.startswith("spacearm_pin."):
                found.append((node.lineno, node.module.removeprefix("spacearm_pin.")))
        elif isinstance(node, ast.Import):
            found += [
                (node.lineno, alias.name.removeprefix("spacearm_pin."))
                for alias in node.names
                if alias.name.startswith("spacearm_pin.")
            ]
    return found


def layer_violations(root: Path) -> list[str]:
    """Every import of a package below ``root`` that goes to a layer above the importer's."""
    found = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        if rel.parts == ("__init__.py",):
            continue  # the top-level package only names its exports (lazily)
        layer = _layer(".".join(rel.with_suffix("").parts))
        allowed = FOUNDATION if layer in FOUNDATION else ALLOWED.get(layer)
        if allowed is None:
            found.append(f"{rel}: module outside every layer (add it to ALLOWED or move it)")
            continue
        for line, target in _imports(path, root):
            if _layer(target) not in FOUNDATION | allowed:
                found.append(f"{rel}:{line} ({layer}) imports {target}")
    return found


def test_no_module_imports_from_a_layer_above_its_own():
    violations = layer_violations(PACKAGE)
    assert not violations, "imports from a layer above:\n" + "\n".join(violations)


def test_the_checker_finds_planted_violations(tmp_path):
    """The walker is not vacuous: upward imports, at the top and inside a function, are found."""
    (tmp_path / "model").mkdir()
    (tmp_path / "model" / "robot.py").write_text(
        "from ..exceptions import SpacearmError\n"
        "from ..motion.profiles import TorqueProfile\n"
        "def f():\n    from spacearm_pin.verify.harness import verify_dynamics\n"
    )
    (tmp_path / "exceptions.py").write_text("from .model import robot\n")
    (tmp_path / "stray.py").write_text("")
    found = layer_violations(tmp_path)
    assert "model/robot.py:2 (model) imports motion.profiles" in found
    assert "model/robot.py:4 (model) imports verify.harness" in found
    assert "exceptions.py:1 (exceptions) imports model" in found
    assert any(v.startswith("stray.py: module outside every layer") for v in found)
    assert len(found) == 4, found

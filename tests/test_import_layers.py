"""Imports point one way, as docs/architecture.md draws the layers: sim <- worker <- service <- clients (over
HTTP: the SDK's models are service.public's, and nothing of sim/ or worker/), and cli/, the `meco` command,
puts them together. Every import statement counts, at the top of a module or inside a function."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# What each top-level package may import of the project's packages.
MAY_IMPORT = {"sim": {"sim"}, "worker": {"sim", "worker"}, "service": {"sim", "worker", "service"},
              "clients": {"clients", "service"}, "cli": {"sim", "worker", "service", "clients", "cli"}}
PACKAGES = set(MAY_IMPORT) | {"tests", "devtools", "scripts", "migrations"}


def imported(path: Path) -> set[str]:
    """The project's top-level packages a module imports."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names & PACKAGES


@pytest.mark.parametrize("layer", sorted(MAY_IMPORT))
def test_a_layer_imports_only_the_layers_below_it(layer: str) -> None:
    wrong = {str(p.relative_to(ROOT)): sorted(imported(p) - MAY_IMPORT[layer])
             for p in sorted((ROOT / layer).rglob("*.py"))}
    assert {path: names for path, names in wrong.items() if names} == {}


def test_clients_import_service_only_for_its_public_models() -> None:
    """The SDK and the benchmarks reach the service over HTTP: of service/, only the models it declares."""
    for path in sorted((ROOT / "clients").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "service":
                assert node.module == "service.public", f"{path.relative_to(ROOT)} imports {node.module}"


def test_the_check_sees_a_wrong_import(tmp_path: Path) -> None:
    module = tmp_path / "m.py"
    module.write_text("import os\nfrom worker.engine import engine\n\ndef f():\n    import sim.twin\n")
    assert imported(module) == {"worker", "sim"}

"""The package's layers read one way: config -> parameters -> model / robot -> simulation ->
measurements -> results -> report, with the command line on top. Checked on the source, so a
new import that reaches back up, or closes a circle, fails here."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "hexleap"
LOWER = ("model", "robot", "planning", "control", "sensors", "sim", "tasks")
UPPER = ("lab", "report", "cli")


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _modules()


def _imports(name: str) -> set[str]:
    """The package modules ``name`` imports, anywhere in its source (inside functions too)."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        found |= {t for t in targets if t in MODULES and t != name}
    return found


def _area(name: str) -> str:
    parts = name.split(".")
    return parts[1] if len(parts) > 1 else ""


@pytest.mark.parametrize("name", sorted(n for n in MODULES if _area(n) in LOWER))
def test_no_lower_layer_module_imports_the_lab_the_report_or_the_command_line(name):
    upward = sorted(t for t in _imports(name) if _area(t) in UPPER)
    assert not upward, f"{name} imports {upward}"


def test_nothing_but_the_command_line_imports_it():
    users = sorted(n for n in MODULES if _area(n) not in ("cli", "", "__main__")
                   and any(_area(t) == "cli" for t in _imports(n)))
    assert not users


def test_the_lab_does_not_import_the_report():
    users = sorted(n for n in MODULES if _area(n) == "lab"
                   and any(_area(t) == "report" for t in _imports(n)))
    assert not users


def test_no_module_imports_circle_back_to_itself():
    graph = {n: _imports(n) for n in MODULES}
    for start in graph:
        seen, stack = set(), list(graph[start])
        while stack:
            m = stack.pop()
            assert m != start, f"{start} reaches itself through its imports"
            if m not in seen:
                seen.add(m)
                stack.extend(graph[m])

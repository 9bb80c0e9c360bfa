"""The estimator's core in layers: the value modules know no file, and no module imports itself round a circle.

Read from the source with ast, so that an import inside a function or under `if TYPE_CHECKING` counts as
much as one at the top: each is a dependency the layering has to allow.
"""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ESTIMATOR = ROOT / "estimator"
PACKAGE = "triadcal.estimator"
# What a thing is, with no file behind it. They import only one another, so neither they nor the plugin
# API, which is made of them, drag in a file format (runfile, results, jsonfile, atomic, calfile, ...).
VALUE_MODULES = {"errors", "model", "nominal", "uncertainty", "trajectory", "limits", "multi.fixture"}


def module_name(path: Path) -> str:
    parts = path.relative_to(ESTIMATOR).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_names(source: str, module: str, is_package: bool = False) -> set[str]:
    """The estimator modules (names relative to the estimator) that `module`'s source imports anywhere in it:
    at the top, in a function, under TYPE_CHECKING. `from X import y` gives X and, if y may be a module, X.y."""
    found = set()
    here = module.split(".") if is_package else module.split(".")[:-1]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(a.name.removeprefix(PACKAGE + ".") for a in node.names if a.name.startswith(PACKAGE + "."))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[:len(here) - (node.level - 1)] + ([node.module] if node.module else [])
                target = ".".join(p for p in base if p)
            elif node.module and (node.module + ".").startswith(PACKAGE + "."):
                target = node.module.removeprefix(PACKAGE).removeprefix(".")
            else:
                continue
            found.add(target)
            found.update(f"{target}.{a.name}".lstrip(".") for a in node.names)
    return found


def estimator_graph() -> dict[str, set[str]]:
    paths = {module_name(p): p for p in ESTIMATOR.rglob("*.py")}
    return {name: {m for m in imported_names(p.read_text(), name, p.name == "__init__.py") if m in paths and m != name}
            for name, p in paths.items()}


def reachable(graph: dict[str, set[str]], start: set[str]) -> set[str]:
    seen, todo = set(), list(start)
    while todo:
        name = todo.pop()
        if name not in seen:
            seen.add(name)
            todo.extend(graph.get(name, ()))
    return seen


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One circle of imports, as the modules along it (the first repeated at the end), or None."""
    done: set[str] = set()

    def visit(name: str, path: list[str]) -> list[str] | None:
        if name in path:
            return path[path.index(name):] + [name]
        if name in done:
            return None
        for imported in sorted(graph[name]):
            cycle = visit(imported, path + [name])
            if cycle:
                return cycle
        done.add(name)
        return None

    return next((c for c in (visit(n, []) for n in sorted(graph)) if c), None)


def test_every_import_is_seen_wherever_it_stands():
    source = (
        "from typing import TYPE_CHECKING\n"
        "import numpy as np\n"
        "from .fusion import fuse\n"
        "from . import session\n"
        "import triadcal.estimator.atomic\n"
        "if TYPE_CHECKING:\n"
        "    from ..results import CalibrationResult\n"
        "def later():\n"
        "    from triadcal.estimator.runfile import RunMeta\n"
    )
    found = imported_names(source, "multi.joint")
    assert {"multi.fusion", "multi.session", "atomic", "results", "runfile"} <= found
    assert not {"typing", "numpy", "fusion"} & found


def test_a_cycle_is_found_and_named():
    assert find_cycle({"model": {"nominal"}, "nominal": {"runfile"}, "runfile": {"model"}}) == [
        "model", "nominal", "runfile", "model"]
    assert find_cycle({"model": set(), "nominal": {"model"}}) is None


def test_the_value_modules_exist():
    assert VALUE_MODULES <= set(estimator_graph())


@pytest.mark.parametrize("value_module", sorted(VALUE_MODULES))
def test_a_value_module_imports_no_file_format(value_module):
    others = estimator_graph()[value_module] - VALUE_MODULES
    assert not others, f"estimator/{value_module} imports {sorted(others)}: a value module imports only value modules"


def test_the_plugin_api_imports_no_file_format():
    graph = estimator_graph()
    api = imported_names((ROOT / "plugins" / "api.py").read_text(), "plugins.api") & set(graph)
    assert api, "plugins/api.py imports nothing of the estimator: the check below would prove nothing"
    others = reachable(graph, api) - VALUE_MODULES
    assert not others, f"plugins/api.py imports, directly or through others, {sorted(others)}"


def test_the_estimator_imports_itself_in_no_circle():
    assert find_cycle(estimator_graph()) is None

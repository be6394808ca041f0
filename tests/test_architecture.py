"""The layer table of ARCHITECTURE.md holds in the code: read from the sources, nothing imported.

Fails on an import against the layer table, an import cycle, an in-function import of a project
module, ``importlib.import_module`` / ``__import__`` of a project module outside the command
table, and a module over 500 lines in the three packages.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("lucontrol_env", "baselines", "benchmarks")
MAX_LINES = 500
#: Modules that may call importlib.import_module, with the reason.
DYNAMIC_IMPORTS = {
    # the command table: only the chosen subcommand's module is imported
    "benchmarks.cli.main",
    # a user's policy spec ``module:object`` names the user's own module
    "baselines.registry",
    # a hyperparameter file may name the user's own wrapper or callback classes
    "baselines.rl.zoo",
}


#: Optional heavy libraries (extras), which may be imported inside functions.
OPTIONAL_LIBRARIES = (
    "torch",
    "stable_baselines3",
    "sb3_contrib",
    "rl_zoo3",
    "casadi",
    "ray",
    "matplotlib",
    "rliable",
    "pandas",
    "torchrl",
    "tensordict",
)
#: Project modules that import an optional library at their top: importing one *is* importing that
#: library, so it may be deferred as the library may (checked below: each really does).
OPTIONAL_EXTRA_MODULES = {"lucontrol_env.envs.sb3_vec", "baselines.rl.train"}


def _layers() -> list[tuple[int, str]]:
    """``(layer, module prefix)`` rows of ARCHITECTURE.md's layer table."""
    rows = []
    for line in (REPO / "ARCHITECTURE.md").read_text().splitlines():
        m = re.match(r"\|\s*(\d+)\s*\|([^|]*)\|", line)
        if m:
            rows += [(int(m.group(1)), p) for p in re.findall(r"`([\w.]+)`", m.group(2))]
    return rows


LAYERS = _layers()


def layer_of(module: str) -> int:
    """The layer of ``module``: the row of the longest prefix that names it."""
    best = (-1, -1)
    for layer, prefix in LAYERS:
        if module == prefix or module.startswith(prefix + "."):
            best = max(best, (len(prefix), layer))
    if best[1] < 0:
        raise AssertionError(f"{module} is in no layer of ARCHITECTURE.md")
    return best[1]


def _modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in sorted((REPO / package).rglob("*.py")):
            parts = path.relative_to(REPO).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(parts)] = path
    return found


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The project module an import target names (``a.b.c`` -> the longest known prefix)."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(tree: ast.AST) -> list[tuple[ast.AST, str, bool]]:
    """``(node, project module, inside a function)`` for every import in ``tree``."""
    in_function: set[int] = set()
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            in_function |= {id(n) for n in ast.walk(fn)}
    found = []
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            target = _resolve(name)
            if target is not None:
                found.append((node, target, id(node) in in_function))
    return found


def _trees() -> dict[str, ast.Module]:
    return {name: ast.parse(path.read_text(), filename=str(path)) for name, path in MODULES.items()}


TREES = _trees()


def test_the_layer_table_covers_every_module_and_is_read():
    assert len(LAYERS) >= 10
    for name in MODULES:
        layer_of(name)


def test_imports_go_down_the_layers():
    upward = []
    for name, tree in TREES.items():
        for node, target, _ in _imports(tree):
            if layer_of(target) > layer_of(name):
                upward.append(
                    f"{name}:{node.lineno} imports {target} (layer {layer_of(target)} > {layer_of(name)})"
                )
    assert upward == []


def test_no_import_cycles():
    graph = {
        name: {t for _, t, _ in _imports(tree) if t != name and not name.startswith(t + ".")}
        for name, tree in TREES.items()
    }
    cycles: list[list[str]] = []
    state: dict[str, int] = {}

    def visit(u: str, stack: list[str]) -> None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == 1:
                cycles.append(stack[stack.index(v) :] + [v])
            elif v not in state:
                visit(v, stack)
        stack.pop()
        state[u] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name, [])
    assert cycles == []


def test_no_project_import_inside_a_function():
    hidden = [
        f"{name}:{node.lineno} imports {target}"
        for name, tree in TREES.items()
        for node, target, inside in _imports(tree)
        if inside and target not in OPTIONAL_EXTRA_MODULES
    ]
    assert hidden == []


def _top_level_libraries(name: str, seen: set[str]) -> set[str]:
    """The optional libraries ``name`` imports at its top, itself or through project modules."""
    if name in seen:
        return set()
    seen.add(name)
    tree = TREES[name]
    found = set()
    for node in tree.body:
        if isinstance(node, ast.Import):
            found |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module.split(".")[0])
    libraries = found & set(OPTIONAL_LIBRARIES)
    for _, target, inside in _imports(tree):
        if not inside:
            libraries |= _top_level_libraries(target, seen)
    return libraries


@pytest.mark.parametrize("module", sorted(OPTIONAL_EXTRA_MODULES))
def test_modules_deferred_as_optional_libraries_load_one_at_their_top(module):
    assert _top_level_libraries(module, set()), f"{module} imports no optional library at its top"


def test_dynamic_imports_only_in_the_command_table():
    found = []
    for name, tree in TREES.items():
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                f = node.func
                called = getattr(f, "attr", getattr(f, "id", ""))
                if called in ("import_module", "__import__") and name not in DYNAMIC_IMPORTS:
                    found.append(f"{name}:{node.lineno} {called}")
    assert found == []


def test_modules_are_at_most_500_lines():
    long = {
        name: n
        for name, path in MODULES.items()
        if (n := len(path.read_text().splitlines())) > MAX_LINES
    }
    assert long == {}


@pytest.mark.parametrize(
    "source, expected",
    [
        ("def f():\n    from lucontrol_env.sim import kernel\n", "inside"),
        ("from benchmarks.cli import main\n", "upward"),
    ],
)
def test_the_checks_find_what_they_look_for(source, expected):
    tree = ast.parse(source)
    found = _imports(tree)
    assert found, "the import was not recognised"
    _, target, inside = found[0]
    if expected == "inside":
        assert inside
    else:
        assert layer_of(target) > layer_of("lucontrol_env.envs.flight_env")

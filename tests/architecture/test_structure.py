"""The package structure the project promises (README, "Architecture").

* no import cycles between the modules of ``alip``, ``twin`` and ``sbo``, counting every import
  statement wherever it stands (module level, inside functions, under ``TYPE_CHECKING``);
* ``alip`` and ``twin`` never import ``sbo``; ``alip`` never imports ``twin``; the one exception
  is the Monte Carlo application ``twin.montecarlo``, which sits above both (it drives twin
  flights through the optimiser's store and evaluators) and which nothing else imports;
* in ``sbo`` only the landing problem module knows ``alip`` and ``twin``;
* no module over 400 lines and no function over 100 lines, unless a comment says why
  (``size-exempt:`` anywhere in the module, ``long-function:`` in the function's first lines).

The graph is read from the source text with :mod:`ast`, so the test needs no imports of the
packages themselves.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("alip", "twin", "sbo")
LANDING_MODULES = {"sbo.landing", "sbo.landing.problem", "sbo.landing.robust"}
APPLICATIONS = ("twin.montecarlo",)
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 100


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    out: dict[str, Path] = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            out[_module_name(path)] = path
    return out


MODULES = _modules()


def _resolve(current: str, is_package: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = current.split(".")
    if not is_package:
        base = base[:-1]
    if node.level > 1:
        base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports_of(name: str) -> set[str]:
    """Modules of the project that ``name`` imports (anywhere in its text)."""
    path = MODULES[name]
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.name == "__init__.py"
    found: set[str] = set()
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(name, is_package, node)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                targets.append(sub if sub in MODULES else base)
        for target in targets:
            # the longest project module that the dotted name starts with
            parts = target.split(".")
            while parts and ".".join(parts) not in MODULES:
                parts.pop()
            if parts and ".".join(parts) != name:
                found.add(".".join(parts))
    return found


def _graph() -> dict[str, set[str]]:
    return {name: imports_of(name) for name in MODULES}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_graph_is_read() -> None:
    graph = _graph()
    assert "alip.solve" in graph["alip"]
    assert any(m.startswith("alip") for m in graph["sbo.landing.problem"])


def test_no_import_cycles() -> None:
    cycles = _cycles(_graph())
    assert cycles == [], "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_cycle_finder_finds_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_layers() -> None:
    graph = _graph()
    upward = [
        f"{m} -> {t}"
        for m, targets in graph.items()
        for t in targets
        if (
            m.startswith(("alip", "twin"))
            and not m.startswith(APPLICATIONS)
            and t.startswith("sbo")
        )
        or (m.startswith("alip") and t.startswith("twin"))
        or (not m.startswith(APPLICATIONS) and t.startswith(APPLICATIONS))
    ]
    assert upward == []


def test_only_the_landing_module_knows_alip_and_twin() -> None:
    graph = _graph()
    knowing = sorted(
        m
        for m, targets in graph.items()
        if m.startswith("sbo") and any(t.startswith(("alip", "twin")) for t in targets)
    )
    assert set(knowing) <= LANDING_MODULES, knowing


def _long_functions(path: Path) -> list[str]:
    lines = path.read_text().splitlines()
    tree = ast.parse("\n".join(lines))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            n = node.end_lineno - node.lineno + 1
            head = "\n".join(lines[node.lineno - 1 : node.lineno + 5])
            if n > MAX_FUNCTION_LINES and "long-function:" not in head:
                out.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({n} lines)")
    return out


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_and_function_sizes(name: str) -> None:
    path = MODULES[name]
    text = path.read_text()
    n = len(text.splitlines())
    assert n <= MAX_MODULE_LINES or "size-exempt:" in text, f"{name}: {n} lines"
    assert _long_functions(path) == []

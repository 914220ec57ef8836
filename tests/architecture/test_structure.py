"""The package structure the project promises (docs/architecture.md; docs/INTERFACES.md).

Four layers, bottom to top, each importing only from the layers below it (under them all,
``cli_common``: the command lines' parser and argument types, which imports none of them):

1. ``alip``: i-loads -> reference trajectory;
2. ``twin``: flies a reference (imports ``alip``, never ``sbo``);
3. the ``sbo`` engine: every ``sbo`` module outside the application (problem protocol, store,
   evaluators, models, search, methods, report core); it knows no landing word;
4. the landing application: :data:`APPLICATION` (``sbo.landing`` and the commands
   ``sbo.optimize`` and ``sbo.montecarlo``); nothing below it imports it.

Inside the engine the stages are ordered too (:data:`ENGINE_STAGES`): a stage imports only its
own or earlier ones. Also checked: no import cycles between modules, counting every import
statement wherever it stands (module level, inside functions, under ``TYPE_CHECKING``); no
landing word in the engine's source (:data:`LANDING_WORDS`); no module over 400 lines and no
function over 100 lines, unless a comment says why (``size-exempt:`` anywhere in the module,
``long-function:`` in the function's first lines).

The graph is read from the source text with :mod:`ast`, so the test needs no imports of the
packages themselves.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("cli_common", "alip", "twin", "sbo")
#: The landing application (layer 4): module-name prefixes and the two command modules.
APPLICATION = ("sbo.landing", "sbo.optimize", "sbo.montecarlo")
#: The engine's stages in import order: a module of one stage imports only from its own stage
#: or an earlier one. ``sbo`` itself (lazy public names) stands above them all.
ENGINE_STAGES: tuple[tuple[str, ...], ...] = (
    ("sbo.config", "sbo.objective", "sbo.seeds", "sbo.provenance", "sbo.numerics"),
    ("sbo.problems",),
    ("sbo.store",),
    ("sbo.result",),
    ("sbo.evaluators", "sbo.models"),
    ("sbo.search",),
    ("sbo.methods",),
    ("sbo.report", "sbo.testing", "sbo.cli"),
)
#: Words the engine's source never uses: the 13 i-load names, the turbulence levels, the
#: touchdown outputs and the Monte Carlo key prefix (the landing application owns them).
LANDING_WORDS: tuple[str, ...] = (
    "qbar_ref_psf",
    "v_land_keas",
    "gamma_steep_deg",
    "x_zero_ft",
    "h_flare_ft",
    "h_cloop_ft",
    "r_flare_ft",
    "sigma_ft",
    "gamma_shallow_deg",
    "x_aim_ft",
    "h_final_flare_ft",
    "hdot_final_fps",
    "h_gear_ft",
    "turbulence",
    "sink_rate_fps",
    "horizontal_velocity_kt",
    "downrange_ft",
    '"mc/',
)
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
    assert "sbo.store.store" in graph["sbo.methods.loop"]


def test_no_import_cycles() -> None:
    cycles = _cycles(_graph())
    assert cycles == [], "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_cycle_finder_finds_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def layer_of(name: str) -> int:
    """0 cli_common, 1 alip, 2 twin, 3 the sbo engine, 4 the landing application (module
    docstring)."""
    if name.startswith(APPLICATION):
        return 4
    return {"cli_common": 0, "alip": 1, "twin": 2, "sbo": 3}[name.split(".")[0]]


def stage_of(name: str) -> int | None:
    """Index of the engine stage of ``name`` in :data:`ENGINE_STAGES` (None: not staged)."""
    for i, stage in enumerate(ENGINE_STAGES):
        if any(name == p or name.startswith(p + ".") for p in stage):
            return i
    return None


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """Imports from a lower layer (or engine stage) to a higher one."""
    out = []
    for m, targets in sorted(graph.items()):
        for t in sorted(targets):
            if layer_of(t) > layer_of(m):
                out.append(f"{m} -> {t}")
            elif layer_of(m) == layer_of(t) == 3 and m != "sbo":
                sm, st = stage_of(m), stage_of(t)
                if st is None or sm is None or st > sm:
                    out.append(f"{m} -> {t} (engine stage)")
    return out


def test_layers() -> None:
    assert upward_imports(_graph()) == []


def test_layer_check_finds_an_upward_import() -> None:
    assert upward_imports({"twin.flight": {"sbo.store.store"}}) == [
        "twin.flight -> sbo.store.store"
    ]
    assert upward_imports({"sbo.store.keys": {"sbo.landing.spec"}}) == [
        "sbo.store.keys -> sbo.landing.spec"
    ]
    assert upward_imports({"sbo.store.store": {"sbo.methods.loop"}}) == [
        "sbo.store.store -> sbo.methods.loop (engine stage)"
    ]
    assert (
        upward_imports({"sbo.methods.loop": {"sbo.store.store"}, "sbo.landing.cli": {"twin"}}) == []
    )


def test_every_engine_module_has_a_stage() -> None:
    unstaged = [m for m in MODULES if layer_of(m) == 3 and m != "sbo" and stage_of(m) is None]
    assert unstaged == []


def landing_words_in(text: str) -> list[str]:
    """The :data:`LANDING_WORDS` that ``text`` contains."""
    return [w for w in LANDING_WORDS if w in text]


def test_the_engine_knows_no_landing_word() -> None:
    found = {
        m: words
        for m, path in sorted(MODULES.items())
        if layer_of(m) == 3 and (words := landing_words_in(path.read_text()))
    }
    assert found == {}


def test_landing_word_check_finds_a_word() -> None:
    assert landing_words_in('KEY = "mc/%06d"  # per flight: sink_rate_fps') == [
        "sink_rate_fps",
        '"mc/',
    ]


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

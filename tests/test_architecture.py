"""The house's floors: no module imports one of a higher layer, and no two modules import
each other (directly or round a loop). Static and function-level (lazy) imports count alike.
docs/architecture.md draws the same layers."""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "semba"

# Lowest first. A room (a subpackage, or a top-level module) may import its own modules and
# those of any lower layer; rooms on one layer do not import each other.
LAYERS: list[set[str]] = [
    {"settings", "jsonio"},
    {"config"},
    {"grasp", "device", "runs", "models"},
    {"data", "plots"},
    {"inference", "perf", "cli_common"},
    {"train", "protocol_compare"},
    {"attack"},
    {"defense"},
    {"sim"},
    {"robot", "experiments"},
    {"zoo"},
    {"cli"},
]


def _module(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Every semba module or package `path` imports, anywhere in it."""
    mod = _module(path)
    pkg = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] == "semba":
                # `from . import x` names a module x; `from .m import f` names module m.
                out |= {f"{target}.{a.name}" for a in node.names} if node.module is None else {target}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == "semba"}
    return out


def _graph() -> dict[str, set[str]]:
    files = {_module(p): p for p in SRC.rglob("*.py")}
    graph = {}
    for mod, path in files.items():
        deps = set()
        for t in _imports(path):
            while t not in files and "." in t:  # `from .pkg import name` where name is not a module
                t = t.rsplit(".", 1)[0]
            if t in files and t != mod:
                deps.add(t)
        graph[mod] = deps
    return graph


def _room(mod: str) -> str:
    parts = mod.split(".")
    return parts[1] if len(parts) > 1 else "semba"


def _layer_of(room: str) -> int:
    for k, rooms in enumerate(LAYERS):
        if room in rooms:
            return k
    raise AssertionError(f"room {room!r} is on no layer: add it to LAYERS (and docs/architecture.md)")


def breaches(graph: dict[str, set[str]]) -> list[str]:
    out = []
    for mod, deps in graph.items():
        a = _room(mod)
        for dep in deps:
            b = _room(dep)
            if a != b and a != "semba" and b != "semba" and _layer_of(b) >= _layer_of(a):
                out.append(f"{mod} (layer {_layer_of(a)}) imports {dep} (layer {_layer_of(b)})")
    return sorted(out)


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_module_imports_a_higher_layer():
    graph = _graph()
    assert sum(len(d) for d in graph.values()) > 100  # the parser sees the imports
    assert breaches(graph) == []


def test_no_two_modules_import_each_other():
    assert cycles(_graph()) == []


def test_the_checks_catch_a_breach_and_a_cycle():
    graph = _graph()
    bad = {**graph, "semba.runs": graph["semba.runs"] | {"semba.attack.config"}}  # the old upward import
    assert any(b.startswith("semba.runs (layer 2) imports semba.attack.config") for b in breaches(bad))
    assert any("semba.runs" in c and "semba.attack.config" in c for c in cycles(bad))


def test_every_room_is_on_one_layer_and_the_docs_draw_them():
    rooms = {_room(m) for m in _graph()} - {"semba"}
    placed = [r for layer in LAYERS for r in layer]
    assert len(placed) == len(set(placed)) and rooms == set(placed)
    doc = (SRC.parents[1] / "docs" / "architecture.md").read_text()
    for k, layer in enumerate(LAYERS):
        line = next((x for x in doc.splitlines() if x.startswith(f"| {k} |")), None)
        assert line is not None, f"docs/architecture.md has no row for layer {k}"
        assert all(f"`{r}`" in line for r in layer), (k, line)


MAX_FUNCTION_LINES = 80  # an orchestrator longer than this is split into named steps


def test_no_function_is_longer_than_the_limit():
    long = []
    for p in SRC.rglob("*.py"):
        for n in ast.walk(ast.parse(p.read_text(), str(p))):
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and n.end_lineno - n.lineno + 1 > MAX_FUNCTION_LINES:
                long.append(f"{_module(p)}.{n.name}: {n.end_lineno - n.lineno + 1} lines")
    assert long == []


def test_a_file_name_is_spelled_in_one_module():
    """A run folder's file names come from their owner (runs.py's types, or the one module that
    writes and reads the file): a name spelled in two modules is two places to change. (Inside
    an f-string a name is part of a message, not a path.)"""
    import ast
    import re
    from collections import defaultdict

    name = re.compile(r"^[A-Za-z0-9_.-]+\.(json|jsonl|csv|md|png|yaml|safetensors|txt|npz|npy|mcap)$")
    where = defaultdict(set)
    src = Path(__file__).resolve().parents[1] / "src" / "semba"
    for f in src.rglob("*.py"):
        tree = ast.parse(f.read_text())
        message = {id(n) for s in ast.walk(tree) if isinstance(s, ast.JoinedStr) for n in ast.walk(s)}
        for node in ast.walk(tree):
            if id(node) not in message and isinstance(node, ast.Constant) and isinstance(node.value, str) \
                    and name.match(node.value):
                where[node.value].add(f.relative_to(src).as_posix())
    spread = {n: sorted(m) for n, m in where.items() if len(m) > 1}
    assert not spread, spread

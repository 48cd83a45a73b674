"""The package's structure: no import cycle, no upward import, every module in a layer.

The layers are the table of docs/architecture.md; a module may import its own layer and
the ones below it. Imports are read with ``ast`` from the whole source, function bodies
included, so that a function-local import cannot hide a cycle.
"""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "drake_mlmpc"


def package_modules() -> dict:
    """{dotted module name: path} of every module of the package."""
    out = {}
    for path in sorted((ROOT / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def imports_of(module: str, path: Path, modules: dict) -> set:
    """The package's modules that ``module`` imports anywhere in its source."""
    is_package = path.name == "__init__.py"
    package = module if is_package else module.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            # "from a import b" imports the module a.b when there is one, else a's name b.
            names = [f"{target}.{alias.name}" if f"{target}.{alias.name}" in modules
                     else target for alias in node.names]
        else:
            continue
        for name in names:
            # "import a.b.c" runs a.b.c; a name that is not a module is its module's.
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name.startswith(PACKAGE) and name != module:
                found.add(name)
    return found


def import_graph() -> dict:
    modules = package_modules()
    return {m: imports_of(m, p, modules) for m, p in modules.items()}


def cycles(graph: dict) -> list:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def declared_layers() -> dict:
    """{module or package prefix: layer} from the table of docs/architecture.md."""
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    layers = {}
    for line in text.splitlines():
        row = re.match(r"\|\s*(\d+)\s*\|([^|]*)\|", line)
        if row:
            for name in re.findall(r"`([a-z_.]+)`", row.group(2)):
                full = PACKAGE if name == PACKAGE else f"{PACKAGE}.{name}"
                assert full not in layers, f"{name} is listed twice in docs/architecture.md"
                layers[full] = int(row.group(1))
    return layers


def layer_of(module: str, layers: dict):
    """The layer of the longest listed prefix of ``module`` below the package itself (None:
    not listed)."""
    name = module
    while name != PACKAGE:  # the package's own __init__ covers itself only
        if name in layers:
            return layers[name]
        name = name.rpartition(".")[0]
    return layers.get(PACKAGE) if module == PACKAGE else None


def test_the_package_has_no_import_cycle():
    found = cycles(import_graph())
    assert not found, "import cycles (function-local imports included): " + "; ".join(
        " <-> ".join(c) for c in found)


def test_every_module_is_in_a_layer_and_imports_none_above_its_own():
    layers = declared_layers()
    graph = import_graph()
    unlisted = [m for m in graph if layer_of(m, layers) is None]
    assert not unlisted, f"modules missing from docs/architecture.md's layers: {unlisted}"
    stale = [name for name in layers if name not in graph and not any(
        m.startswith(name + ".") for m in graph)]
    assert not stale, f"docs/architecture.md lists modules that do not exist: {stale}"
    upward = [f"{m} (layer {layer_of(m, layers)}) imports {d} (layer {layer_of(d, layers)})"
              for m, deps in sorted(graph.items()) for d in sorted(deps)
              if layer_of(d, layers) > layer_of(m, layers)]
    assert not upward, "upward imports:\n" + "\n".join(upward)


def test_the_import_walk_sees_function_local_imports(tmp_path):
    """The walk itself: a cycle closed only inside a function body is found."""
    (tmp_path / "a.py").write_text("def f():\n    from .b import g\n")
    (tmp_path / "b.py").write_text("from .a import f\n")
    modules = {f"{PACKAGE}.a": tmp_path / "a.py", f"{PACKAGE}.b": tmp_path / "b.py"}
    graph = {m: imports_of(m, p, modules) for m, p in modules.items()}
    assert cycles(graph) == [[f"{PACKAGE}.a", f"{PACKAGE}.b"]]

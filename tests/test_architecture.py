"""The package's structure: wings in layers, no import cycle, no upward import, a short chain.

The layers are the table of docs/architecture.md, one row per wing; a module may import
its own layer and the ones below it. Imports are read with ``ast`` from the whole source,
function bodies included, so that a function-local import cannot hide a cycle. A wing (a
subpackage) counts as one room, a flat module as one: no cycle between rooms, and no
chain of imports longer than MAX_ROOMS rooms.
"""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "drake_mlmpc"
#: The longest chain of rooms (wings and flat modules) an import may pass through.
MAX_ROOMS = 10
#: The flat modules allowed beside the wings.
FLAT = {"drake_mlmpc.cli"}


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
        row = re.match(r"\|\s*(\d+)\s*\|\s*`([a-z_.]+)`\s*\|", line)
        if row:
            name = row.group(2)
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


def room_of(module: str) -> str:
    """The room of a module: its wing (the subpackage below the package), or itself."""
    return ".".join(module.split(".")[:2])


def room_graph(graph: dict) -> dict:
    rooms = {room_of(m): set() for m in graph}
    for m, deps in graph.items():
        rooms[room_of(m)] |= {room_of(d) for d in deps if room_of(d) != room_of(m)}
    return rooms


def longest_chain(graph: dict) -> list:
    """The longest import chain of an acyclic graph, as a list of its nodes."""
    memo = {}

    def from_(v):
        if v not in memo:
            memo[v] = [v] + max((from_(w) for w in sorted(graph[v])), key=len, default=[])
        return memo[v]
    return max((from_(v) for v in sorted(graph)), key=len, default=[])


def test_the_wings_have_no_cycle_and_a_short_chain():
    rooms = room_graph(import_graph())
    found = cycles(rooms)
    assert not found, "cycles between wings: " + "; ".join(" <-> ".join(c) for c in found)
    chain = longest_chain(rooms)
    assert len(chain) <= MAX_ROOMS, (f"an import chain of {len(chain)} rooms (at most "
                                     f"{MAX_ROOMS}): " + " -> ".join(chain))


def test_each_wing_is_one_row_and_only_the_allowed_modules_are_flat():
    layers = declared_layers()
    graph = import_graph()
    flat = {m for m in graph if m.count(".") == 1
            and not (ROOT / PACKAGE / m.split(".")[1]).is_dir()}
    assert flat <= FLAT, f"flat modules beside the wings: {sorted(flat - FLAT)}"
    deep = [name for name in layers if name.count(".") > 1]
    assert not deep, f"docs/architecture.md lists modules inside a wing: {deep}"
    missing = sorted({room_of(m) for m in graph} - set(layers))
    assert not missing, f"wings missing from docs/architecture.md's table: {missing}"


def test_the_chain_check_can_fail():
    """The room graph and the chain on a made-up package: a wing-level cycle is found and an
    11-room chain is longer than the limit."""
    graph = {f"{PACKAGE}.a.x": {f"{PACKAGE}.b.y"}, f"{PACKAGE}.b.y": {f"{PACKAGE}.a.z"},
             f"{PACKAGE}.a.z": set()}
    assert cycles(room_graph(graph)) == [[f"{PACKAGE}.a", f"{PACKAGE}.b"]]
    line = {f"{PACKAGE}.w{i}.m": ({f"{PACKAGE}.w{i + 1}.m"} if i < 10 else set())
            for i in range(11)}
    assert len(longest_chain(room_graph(line))) == 11 > MAX_ROOMS



if __name__ == "__main__":  # python tests/test_architecture.py: the house's numbers
    graph = import_graph()
    rooms = room_graph(graph)
    chain = longest_chain(rooms)
    flat = sorted(m for m in rooms if m.count(".") == 1
                  and not (ROOT / PACKAGE / m.split(".")[1]).is_dir())
    print(f"modules {len(graph)}, import edges {sum(len(d) for d in graph.values())}; rooms "
          f"{len(rooms)}, {len(flat)} of them flat modules; edges between rooms "
          f"{sum(len(d) for d in rooms.values())}")
    print(f"longest chain: {len(chain)} rooms: " + " -> ".join(chain))

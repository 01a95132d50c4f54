"""The layers of docs/architecture.md hold in the code: every module has a layer, imports go
only to its own layer or below, no cycles, no private names imported across modules."""
import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "src" / "sphdem"


def layer_table() -> dict[str, int]:
    """module (relative to sphdem) -> layer number, from docs/architecture.md."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    block = text[text.index("<!-- layers -->"):text.index("<!-- end layers -->")]
    layers = {}
    for line in block.splitlines():
        match = re.match(r"\|\s*(\d+) [^|]*\|([^|]*)\|", line)
        if match:
            for module in match.group(2).split(","):
                layers[module.strip()] = int(match.group(1))
    return layers


def modules() -> dict[str, Path]:
    """Every module by its name relative to sphdem; a package's __init__ by the package's name
    ("sphdem" for the root), left out when it imports nothing (a docstring only)."""
    found = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts[-1] == "__init__":
            if not any(isinstance(node, (ast.Import, ast.ImportFrom))
                       for node in ast.walk(ast.parse(path.read_text()))):
                continue
            parts = parts[:-1] or ("sphdem",)
        found[".".join(parts)] = path
    return found


def imports(name: str, path: Path) -> list[tuple[str, str]]:
    """(imported module, imported name) of every sphdem import in the module, function-level
    imports included."""
    package = [] if name == "sphdem" else name.split(".")[:-1]
    if path.name == "__init__.py" and name != "sphdem":
        package = name.split(".")  # a package's relative imports start from itself
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom):
            continue
        if node.level:
            base = package[:len(package) - node.level + 1]
            target = ".".join(base + ([node.module] if node.module else []))
        elif (node.module or "").startswith("sphdem"):
            target = node.module.removeprefix("sphdem").lstrip(".")
        else:
            continue
        for alias in node.names:
            found.append((target, alias.name))
    return found


def graph():
    mods = modules()
    edges, private = {}, []
    for name, path in mods.items():
        edges[name] = set()
        for target, imported in imports(name, path):
            full = f"{target}.{imported}" if target else imported
            dest = full if full in mods else target
            if dest in mods and dest != name:
                edges[name].add(dest)
                if imported.startswith("_") and dest == target:
                    private.append(f"{name} imports {target}.{imported}")
    return edges, private


def test_every_module_has_a_layer():
    layers = layer_table()
    missing = sorted(set(modules()) - set(layers))
    stale = sorted(set(layers) - set(modules()))
    assert not missing, f"modules with no layer in docs/architecture.md: {missing}"
    assert not stale, f"docs/architecture.md names modules that do not exist: {stale}"


def test_no_module_imports_upward():
    layers = layer_table()
    edges, _ = graph()
    upward = [f"{a} (layer {layers[a]}) imports {b} (layer {layers[b]})"
              for a, targets in edges.items() for b in targets
              if a in layers and b in layers and layers[b] > layers[a]]
    assert not upward, "\n".join(upward)


def test_no_cycles_and_no_private_imports():
    edges, private = graph()
    assert not private, "\n".join(private)
    state = {}

    def visit(node, path):
        state[node] = "open"
        for nxt in sorted(edges[node]):
            if state.get(nxt) == "open":
                raise AssertionError("import cycle: " + " -> ".join(path + [node, nxt]))
            if nxt not in state:
                visit(nxt, path + [node])
        state[node] = "done"

    for node in sorted(edges):
        if node not in state:
            visit(node, [])

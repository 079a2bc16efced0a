"""The architecture of DESIGN.md, checked on the source: imports run one way.

Every module's imports (top-level and inside functions) are read from its AST.  Reference:
DESIGN.md's layer table: numerics (io, fatigue, mechanics, solvers) at the bottom, scene
loading above them, runs above that, then batch, and the command line on top; ``cable_sim``
never imports ``ros_node`` or ``viz`` except from ``cable_sim.cli``; ``viz`` imports neither
``cable_sim`` nor ``ros_node`` beyond ``ros_node.bag`` (its documented bag reader).
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("cable_sim", "ros_node", "viz")

#: cable_sim sub-package -> layer; a module may import its own layer or lower ones
LAYERS = {"io": 0, "fatigue": 0, "mechanics": 1, "solvers": 2, "scene": 3, "runs": 4,
          "batch": 5, "cli": 6}
MAX_LINES = 500


def _modules():
    out = {}
    for pkg in PACKAGES:
        for p in sorted((ROOT / pkg).rglob("*.py")):
            rel = p.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = p
    return out


def _imports(name, path):
    """Project modules imported by a module (absolute and relative imports)."""
    tree = ast.parse(path.read_text())
    pkg = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)
    return {m for m in found if m.split(".")[0] in PACKAGES}


MODULES = _modules()
GRAPH = {m: {i for i in _imports(m, p) if i in MODULES and i != m} for m, p in MODULES.items()}


def _layer(module):
    parts = module.split(".")
    if parts[0] != "cable_sim" or len(parts) < 2:
        return None
    return LAYERS.get(parts[1])


def test_no_import_cycles():
    """Reference: a module graph with imports running one way has no cycle."""
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(GRAPH[m]):
            if state.get(n) == 1:
                cycles.append(stack[stack.index(n):] + [n])
            elif n not in state:
                visit(n)
        stack.pop()
        state[m] = 2
    for m in sorted(GRAPH):
        if m not in state:
            visit(m)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("cable_sim.")))
def test_cable_sim_imports_only_downward(module):
    """Reference: DESIGN.md's layer table."""
    mine = _layer(module)
    bad = []
    for imp in GRAPH[module]:
        root = imp.split(".")[0]
        if root in ("ros_node", "viz") and not module.startswith("cable_sim.cli"):
            bad.append(imp)
        lay = _layer(imp)
        if mine is not None and lay is not None and lay > mine:
            bad.append(imp)
    assert not bad, f"{module} imports upward: {sorted(bad)}"


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("viz")))
def test_viz_uses_only_documented_contracts(module):
    """viz reads run folders and bags through their contracts: no cable_sim internals, and
    of ros_node only its bag reader."""
    bad = [i for i in GRAPH[module] if i.startswith("cable_sim")
           or (i.startswith("ros_node") and not i.startswith("ros_node.bag"))]
    assert not bad, f"{module} imports {sorted(bad)}"


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("ros_node")))
def test_ros_node_does_not_use_the_command_line(module):
    """ros_node wraps cable_sim's runs, never its command line."""
    bad = [i for i in GRAPH[module] if i.startswith("cable_sim.cli")]
    assert not bad, f"{module} imports {sorted(bad)}"


def test_modules_are_small():
    """STYLE.md: one concern a module; none over about 500 lines."""
    big = {m: n for m, p in MODULES.items() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not big, f"modules over {MAX_LINES} lines: {big}"

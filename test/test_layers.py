"""The package's shape (docs/DEVELOPING.md, "Layers"): every import - at the top or inside a
function - looks down the layers, never across to a sibling package or up; no private
module is imported from outside its package; every package names its public API."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit

ROOT = Path(__file__).resolve().parents[1] / "mns_ros"

# Bottom to top. Modules at the package root form layer 0.
LAYERS = (
    ("(root)",),
    ("models", "sim"),
    ("motor", "data"),
    ("pipeline",),
    ("ros",),
    ("nodes", "bags"),
    ("client",),
    ("cli", "bench"),
)
LAYER = {part: i for i, parts in enumerate(LAYERS) for part in parts}


def _part(module: str) -> str:
    """'mns_ros.nodes.msom' -> 'nodes'; root modules ('mns_ros.body') -> '(root)'."""
    parts = module.split(".")
    if parts[-1] == "__main__" and len(parts) == 2:
        return "cli"  # `python -m mns_ros`: the command's entry point
    if len(parts) >= 2 and (ROOT / parts[1]).is_dir():
        return parts[1]
    return "(root)" if parts[0] == "mns_ros" else "(outside)"


def _imports():
    """(importing module, imported module, line) for every import of mns_ros modules."""
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT.parent).with_suffix("")
        module = ".".join(rel.parts)
        package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
        if path.name == "__init__.py":
            module = package = module.removesuffix(".__init__")
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                names = [a.name for a in node.names]
                if target.startswith("mns_ros"):
                    # `from . import x` / `from ..sim import camera`: the names may be modules
                    for n in names:
                        sub = f"{target}.{n}"
                        as_module = (ROOT.parent / sub.replace(".", "/")).with_suffix(".py")
                        yield module, sub if as_module.exists() else target, node.lineno
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("mns_ros"):
                        yield module, a.name, node.lineno


def test_every_import_looks_down_the_layers():
    wrong = []
    for src, target, line in _imports():
        a, b = _part(src), _part(target)
        if a == b:
            continue
        if LAYER[b] >= LAYER[a]:
            wrong.append(f"{src}:{line} imports {target} ({b}, layer {LAYER[b]} >= {LAYER[a]})")
    assert not wrong, "\n".join(wrong)


def test_no_private_module_is_imported_from_outside_its_package():
    wrong = []
    for src, target, line in _imports():
        parts = target.split(".")
        private = [i for i, p in enumerate(parts) if p.startswith("_") and p != "__init__"]
        if not private:
            continue
        owner = ".".join(parts[: private[0]])
        if not src.startswith(owner + ".") and src != owner:
            wrong.append(f"{src}:{line} imports the private {target}")
    assert not wrong, "\n".join(wrong)


def test_every_package_names_its_public_api():
    missing = []
    for init in sorted(ROOT.glob("*/__init__.py")):
        tree = ast.parse(init.read_text())
        targets = [t for n in tree.body if isinstance(n, ast.Assign) for t in n.targets]
        targets += [n.target for n in tree.body if isinstance(n, ast.AnnAssign)]
        names = [t.id for t in targets if isinstance(t, ast.Name)]
        if "__all__" not in names:
            missing.append(str(init.relative_to(ROOT.parent)))
    assert not missing, f"packages without __all__: {missing}"


def test_the_layer_table_covers_every_package():
    packages = {p.name for p in ROOT.iterdir() if (p / "__init__.py").exists()}
    assert packages <= set(LAYER), f"not in LAYERS: {sorted(packages - set(LAYER))}"

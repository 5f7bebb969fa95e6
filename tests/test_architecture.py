"""The package layers of docs/architecture.md: a module may import its own layer and those below.

Reads every module's imports (at module level and inside functions) from its source, so a lower
layer that reaches up — even lazily, to dodge an import cycle — fails here with its name.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "activeshell"

#: lowest first; a module may import from its own layer and the layers before it
LAYERS = [
    {"errors", "enums", "formula", "settings"},
    {"fem"},
    {"geometry"},
    {"model", "activity"},
    {"solver"},
    {"io"},
    {"analysis"},
    {"observers", "simulation", "sweep", "inspection"},
    {"cli", "__init__", "__main__", "examples"},
]
#: modules allowed to import inside functions: the command line keeps `activeshell --help`
#: fast by importing a command's machinery only when the command runs
LAZY_ALLOWED = {"cli"}


def _layer(top: str) -> int:
    for i, names in enumerate(LAYERS):
        if top in names:
            return i
    raise AssertionError(f"activeshell.{top} is in no layer of docs/architecture.md")


def _imports(path: Path):
    """(imported activeshell module, line, inside a function?) for each import in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    functions = [n for n in ast.walk(tree)
                 if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]
    nested = {id(m) for f in functions for m in ast.walk(f)}
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            if name == "activeshell" or name.startswith("activeshell."):
                yield name, node.lineno, id(node) in nested


MODULES = sorted(PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=[str(p.relative_to(PACKAGE)) for p in MODULES])
def test_no_module_imports_a_higher_layer_or_imports_lazily(path):
    own = path.relative_to(PACKAGE).parts[0].removesuffix(".py")
    for name, line, lazy in _imports(path):
        parts = name.split(".")
        if len(parts) == 1:  # "import activeshell": the public API, top layer only
            assert _layer(own) == len(LAYERS) - 1, f"{path.name}:{line} imports activeshell"
            continue
        target = parts[1]
        assert _layer(target) <= _layer(own), (
            f"{path.relative_to(PACKAGE)}:{line} imports {name}, a higher layer")
        assert not lazy or own in LAZY_ALLOWED, (
            f"{path.relative_to(PACKAGE)}:{line} imports {name} inside a function")


def test_every_package_is_in_a_layer():
    tops = {p.relative_to(PACKAGE).parts[0].removesuffix(".py") for p in MODULES}
    for top in tops:
        _layer(top)


#: the modules that may name a kind of cell: the kinds themselves and the one factory
KIND_MODULES = {"solver/cells/__init__.py", "solver/cells/base.py",
                "solver/cells/triangulated.py", "solver/cells/axisymmetric.py"}
MESH_TYPES = {"Meridian", "SurfaceMesh", "TriangulatedCell", "AxisymmetricCell"}


def _kind_tests(tree: ast.AST):
    """(line, what) for each test of the kind of cell: an isinstance against a mesh or cell
    type, a comparison with ``Shape.AXISYMMETRIC``, a checkpoint key of one kind."""
    for node in ast.walk(tree):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                and node.func.id == "isinstance" and len(node.args) == 2):
            named = {n.id for n in ast.walk(node.args[1]) if isinstance(n, ast.Name)}
            if named & MESH_TYPES:
                yield node.lineno, f"isinstance(..., {sorted(named & MESH_TYPES)})"
        if (isinstance(node, ast.Attribute) and node.attr == "AXISYMMETRIC"
                and isinstance(node.value, ast.Name) and node.value.id == "Shape"):
            yield node.lineno, "Shape.AXISYMMETRIC"
        if isinstance(node, ast.Constant) and node.value == "meridian_mirrored":
            yield node.lineno, "the checkpoint key 'meridian_mirrored'"


@pytest.mark.parametrize("path", MODULES, ids=[str(p.relative_to(PACKAGE)) for p in MODULES])
def test_no_module_tests_the_kind_of_cell_outside_the_kinds(path):
    rel = path.relative_to(PACKAGE).as_posix()
    if rel in KIND_MODULES:
        return
    found = list(_kind_tests(ast.parse(path.read_text(encoding="utf-8"))))
    assert not found, f"{rel} tests the kind of cell: " + ", ".join(
        f"line {line}: {what}" for line, what in found)


def test_the_kind_test_finds_what_it_looks_for():
    # the check above must be able to fail: each form it forbids is found in a sample
    sample = ast.parse("isinstance(m, Meridian)\nif s is Shape.AXISYMMETRIC: pass\n"
                       "'meridian_mirrored' in d\nisinstance(m, (SurfaceMesh, int))\n")
    assert sorted(line for line, _ in _kind_tests(sample)) == [1, 2, 3, 4]

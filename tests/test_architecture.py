"""The architecture of the package: no import cycle between its modules.

The import graph is built by grimp (the library under import-linter) from the source: every
``import`` statement that can run counts, at module level or inside a function (a lazy import);
those under ``if TYPE_CHECKING:`` never run and are left out. A cycle is a strongly connected component of more than one
module (Tarjan's algorithm), or a module that imports itself. The layer contract between the
sub-packages is import-linter's (``lint-imports``, pyproject.toml); this test keeps the modules
inside a layer acyclic as well, and shows on a planted package that it finds a cycle.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import grimp

import srhc_drake


def import_cycles(package: str) -> list[list[str]]:
    """The import cycles of ``package``: its strongly connected components with more than one
    module, each sorted, plus every module that imports itself."""
    graph = grimp.build_graph(package, cache_dir=None, exclude_type_checking_imports=True)
    modules = sorted(graph.modules)
    edges = {m: sorted(graph.find_modules_directly_imported_by(m) & graph.modules) for m in modules}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []
    counter = 0

    def visit(root: str) -> None:  # Tarjan, iterative (no recursion limit on long chains)
        nonlocal counter
        work = [(root, iter(edges[root]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, it = work[-1]
            for nxt in it:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(edges[nxt])))
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        m = stack.pop()
                        on_stack.discard(m)
                        component.append(m)
                        if m == node:
                            break
                    if len(component) > 1 or node in edges[node]:
                        cycles.append(sorted(component))

    for m in modules:
        if m not in index:
            visit(m)
    return sorted(cycles)


#: import cycles allowed (none: the last two, between a dispatcher and the modules it dispatches
#: to, were split up). The test fails on any cycle not listed here, and on an entry here that no
#: longer is one (so the list only shrinks).
KNOWN_CYCLES: list[list[str]] = []


def test_no_import_cycle():
    assert srhc_drake.__name__ == "srhc_drake"
    assert import_cycles("srhc_drake") == sorted(KNOWN_CYCLES)


def test_a_planted_cycle_is_found(tmp_path, monkeypatch):
    """A package whose module ``a`` imports ``b`` at module level and ``b`` imports ``a`` inside a
    function (the lazy import that hides a cycle at run time) has the cycle {a, b}; ``c``, which
    only imports ``a``, is not in it."""
    pkg = tmp_path / "planted_cycle"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from planted_cycle import b\n")
    (pkg / "b.py").write_text(
        textwrap.dedent(
            """
            def f():
                from planted_cycle.a import g
                return g
            """
        )
    )
    (pkg / "c.py").write_text("import planted_cycle.a\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        assert import_cycles("planted_cycle") == [["planted_cycle.a", "planted_cycle.b"]]
    finally:
        sys.modules.pop("planted_cycle", None)


def _leaf_systems():
    """``(path, class node)`` of every class deriving from Drake's ``LeafSystem`` in the package."""
    import ast
    from pathlib import Path

    root = Path(srhc_drake.__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ClassDef) and any(
                getattr(b, "id", getattr(b, "attr", None)) == "LeafSystem" for b in node.bases
            ):
                yield path, node


def test_every_leaf_system_lists_its_ports():
    """Drake's convention: a ``.. pydrake_system::`` block with the system's name and every port
    it declares (``Declare*InputPort("name", ...)``, ``Declare*OutputPort("name", ...)``)."""
    import ast

    found = 0
    for path, node in _leaf_systems():
        found += 1
        doc = ast.get_docstring(node) or ""
        assert ".. pydrake_system::" in doc, f"{path.name}: {node.name}"
        block = doc.split(".. pydrake_system::", 1)[1]
        assert f"name: {node.name}" in block, f"{path.name}: {node.name}"
        for call in ast.walk(node):
            if (
                isinstance(call, ast.Call)
                and isinstance(call.func, ast.Attribute)
                and call.func.attr.startswith("Declare")
                and call.func.attr.endswith(("InputPort", "OutputPort"))
                and call.args
                and isinstance(call.args[0], ast.Constant)
            ):
                port = call.args[0].value
                assert f"- {port}" in block, f"{node.name}: port {port} not listed"
    assert found >= 9


PACKAGES = (
    "srhc_drake",
    "srhc_drake.core",
    "srhc_drake.scenario",
    "srhc_drake.exitlaw",
    "srhc_drake.planning",
    "srhc_drake.engine",
    "srhc_drake.systems",
    "srhc_drake.robots",
    "srhc_drake.viz",
    "srhc_drake.world",
    "srhc_drake.diagrams",
    "srhc_drake.analysis",
)


def test_the_public_names_resolve():
    """Every name in a package's ``__all__`` resolves (to the object its module defines)."""
    import importlib

    for name in PACKAGES:
        package = importlib.import_module(name)
        assert package.__all__, name
        for attr in package.__all__:
            assert getattr(package, attr) is not None, f"{name}.{attr}"
    assert srhc_drake.load_scenario("paper_fig2").n == 2


def test_import_srhc_drake_is_cheap():
    """``import srhc_drake`` imports no pydrake, numba or upper layer (the names of those are
    imported at their first use); loading a scenario adds Drake's YAML loader only."""
    import subprocess

    code = (
        "import sys\n"
        "import srhc_drake\n"
        "assert 'simulate' in srhc_drake.__all__\n"
        "assert 'pydrake' not in sys.modules and 'numpy' not in sys.modules\n"
        "from srhc_drake import load_scenario\n"
        "load_scenario('paper_fig2')\n"
        "heavy = ('numba', 'matplotlib', 'srhc_drake.planning', 'srhc_drake.diagrams',\n"
        "         'srhc_drake.analysis', 'srhc_drake.cli')\n"
        "bad = sorted(m for m in heavy if m in sys.modules)\n"
        "assert not bad, bad\n"
    )
    subprocess.run(
        [sys.executable, "-c", code], check=True, cwd=Path(__file__).resolve().parents[1]
    )


# ------------------------------------------------------------------ private cross-module imports
def _module_files(root: Path, package: str) -> dict[str, Path]:
    """Module name -> source file of every module under ``root`` (the directory of ``package``);
    the layers installed through a symlink (analysis, diagrams, cli) are walked from their own
    directories, beside the package."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).with_suffix("").parts
        parts = rel[:-1] if rel[-1] == "__init__" else rel
        out[".".join((package, *parts))] = path
    return out


def private_imports(files: dict[str, Path]) -> list[str]:
    """``module:line: name`` of every use of another module's private name: ``from X import _y``
    (relative imports resolved), and ``X._y`` where ``X`` is a module bound by an import of a
    module of ``files``. A module's own private names, dunders and ``_`` itself are fine."""
    import ast

    known = set(files)
    found = []
    for me, path in files.items():
        tree = ast.parse(path.read_text())
        pkg = me if path.name == "__init__.py" else me.rpartition(".")[0]
        bound: dict[str, str] = {}  # local name -> module it names
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                mod = node.module or ""
                if node.level:
                    base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                    mod = ".".join([*base, mod] if mod else base)
                for a in node.names:
                    private = a.name.startswith("_") and not a.name.startswith("__")
                    if private and mod != me:
                        found.append(f"{me}:{node.lineno}: from {mod} import {a.name}")
                    if f"{mod}.{a.name}" in known:
                        bound[a.asname or a.name] = f"{mod}.{a.name}"
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name in known and a.asname:
                        bound[a.asname] = a.name
        for node in ast.walk(tree):
            if not (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)):
                continue
            private = node.attr.startswith("_") and not node.attr.startswith("__")
            target = bound.get(node.value.id)
            if private and target is not None and target != me:
                found.append(f"{me}:{node.lineno}: {target}.{node.attr}")
    return sorted(found)


def _project_files() -> dict[str, Path]:
    """Every module of srhc_drake, the symlinked layers read from their own directories."""
    root = Path(__file__).resolve().parents[1]
    package = root / "srhc_drake"
    files = {
        name: path
        for name, path in _module_files(package, "srhc_drake").items()
        if not (package / path.relative_to(package).parts[0]).is_symlink()
    }
    for layer in ("analysis", "diagrams", "cli"):
        files.update(_module_files(root / layer, f"srhc_drake.{layer}"))
    return files


def test_no_module_imports_another_modules_private_names():
    assert private_imports(_project_files()) == []


def test_a_planted_private_import_is_found(tmp_path):
    """``from pkg.a import _hidden``, ``from .a import _hidden`` and ``a._hidden`` (``a`` bound by
    ``from pkg import a``) in ``b`` are found; ``a`` using its own ``_hidden`` is not."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def _hidden():\n    return 1\n\n\nx = _hidden()\n")
    (pkg / "b.py").write_text(
        "from pkg.a import _hidden\nfrom .a import _hidden as h\nfrom pkg import a\n\n"
        "y = a._hidden()\n"
    )
    files = _module_files(pkg, "pkg")
    assert private_imports(files) == [
        "pkg.b:1: from pkg.a import _hidden",
        "pkg.b:2: from pkg.a import _hidden",
        "pkg.b:5: pkg.a._hidden",
    ]


# ------------------------------------------------------------------ function length
#: the most lines (from ``def`` to the function's last line, its docstring included) of a function
#: that is not a numba kernel (issue 22, acceptance)
MAX_FUNCTION_LINES = 120

#: functions over the limit, as ``module.function`` (none: every one has been split). The test
#: fails on any other long function, and on an entry here that is no longer long (so the list
#: only shrinks).
LONG_FUNCTIONS: list[str] = []

_JIT = "srhc_drake.core.jit"


def _kernel_names(tree) -> tuple[set[str], set[str]]:
    """The local names of the kernel decorator (``from srhc_drake.core.jit import kernel [as k]``)
    and of the module that defines it (``import srhc_drake.core.jit as jit``, ``from
    srhc_drake.core import jit``) in a module's syntax tree."""
    import ast

    decorators: set[str] = set()
    modules: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module == _JIT:
            decorators |= {a.asname or a.name for a in node.names if a.name == "kernel"}
        elif isinstance(node, ast.ImportFrom) and node.module == "srhc_drake.core":
            modules |= {a.asname or a.name for a in node.names if a.name == "jit"}
        elif isinstance(node, ast.Import):
            modules |= {a.asname for a in node.names if a.name == _JIT and a.asname}
    return decorators, modules


def _is_kernel(fn, decorators: set[str], modules: set[str]) -> bool:
    """Whether ``fn`` is decorated with the project's kernel decorator, bare (``@kernel``) or
    with options (``@kernel(inline=True)``), by its own name or through its module."""
    import ast

    for dec in fn.decorator_list:
        target = dec.func if isinstance(dec, ast.Call) else dec
        if isinstance(target, ast.Name) and target.id in decorators:
            return True
        if (
            isinstance(target, ast.Attribute)
            and target.attr == "kernel"
            and isinstance(target.value, ast.Name)
            and target.value.id in modules
        ):
            return True
    return False


def _functions(node, prefix: str):
    """``(qualified name, node)`` of every function below ``node``: methods and nested functions
    included, named through their classes and enclosing functions."""
    import ast

    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield f"{prefix}.{child.name}", child
            yield from _functions(child, f"{prefix}.{child.name}")
        elif isinstance(child, ast.ClassDef):
            yield from _functions(child, f"{prefix}.{child.name}")
        else:
            yield from _functions(child, prefix)


def long_functions(files: dict[str, Path], limit: int = MAX_FUNCTION_LINES) -> list[str]:
    """``module.function: lines`` of every function of ``files`` longer than ``limit`` lines from
    ``def`` to its end, numba kernels left out."""
    import ast

    found = []
    for module, path in files.items():
        tree = ast.parse(path.read_text())
        decorators, modules = _kernel_names(tree)
        for name, fn in _functions(tree, module):
            lines = fn.end_lineno - fn.lineno + 1
            if lines > limit and not _is_kernel(fn, decorators, modules):
                found.append(f"{name}: {lines}")
    return sorted(found)


def test_no_long_function():
    """No function but a numba kernel has more than :data:`MAX_FUNCTION_LINES` lines, apart from
    :data:`LONG_FUNCTIONS` (each of which still is long)."""
    found = long_functions(_project_files())
    names = [f.split(":")[0] for f in found]
    assert [f for f, n in zip(found, names) if n not in LONG_FUNCTIONS] == []
    assert sorted(set(LONG_FUNCTIONS) - set(names)) == [], "no longer long: drop from the list"


def test_a_planted_long_function_is_found(tmp_path):
    """A 121-line function, method and nested function are found; a 120-line function and 130-line
    kernels (``@kernel``, ``@kernel(inline=True)``, ``@jit.kernel``) are not, while a 130-line
    function under another decorator named ``kernel`` (not the project's) is."""

    def body(n: int) -> str:  # the n - 1 lines after a ``def`` line
        return "".join(f"    x{i} = {i}\n" for i in range(n - 1))

    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text(
        "from srhc_drake.core.jit import kernel\nfrom srhc_drake.core import jit\n\n\n"
        f"def long():\n{body(121)}\n\n"
        f"def ok():\n{body(120)}\n\n"
        f"@kernel\ndef k1():\n{body(130)}\n\n"
        f"@kernel(inline=True)\ndef k2():\n{body(130)}\n\n"
        f"@jit.kernel(parallel=True)\ndef k3():\n{body(130)}\n\n"
        "class C:\n"
        + textwrap.indent(f"def method(self):\n{body(121)}", "    ")
        + f"\n\ndef outer():\n    def inner():\n{textwrap.indent(body(121), '    ')}"
        "    return inner\n"
    )
    (pkg / "b.py").write_text(f"from other import kernel\n\n\n@kernel\ndef k():\n{body(130)}")
    files = _module_files(pkg, "pkg")
    assert long_functions(files) == [
        "pkg.a.C.method: 121",
        "pkg.a.long: 121",
        "pkg.a.outer.inner: 121",
        "pkg.a.outer: 123",
        "pkg.b.k: 130",
    ]

"""The package's import structure, read from its source (``ast``, nothing imported): no
import circles, and reading a config loads neither the workflows nor the conformal module."""

import ast
import functools
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_checking_only(node: ast.AST, parents: dict) -> bool:
    """Whether ``node`` sits under ``if TYPE_CHECKING:`` (no import at run time)."""
    while node in parents:
        node = parents[node]
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            return True
    return False


def imports_of(path: Path, modules: set[str], root: Path = ROOT) -> set[str]:
    """The package modules ``path`` imports at run time, at module level or in a function.

    ``from a.b import c`` is an import of ``a.b.c`` when that is a module, else of ``a.b``;
    relative imports are resolved against the file's package.
    """
    tree = ast.parse(path.read_text())
    parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
    own = module_name(path, root)
    package = own if path.name == "__init__.py" else own.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if not isinstance(node, ast.Import | ast.ImportFrom) or _type_checking_only(node,
                                                                                   parents):
            continue
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        else:
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                       for a in node.names]
        found.update(t for t in targets if t in modules and t != own)
    return found


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """Module -> the package modules it imports, for every module of ``root/cct_drake``."""
    paths = sorted((root / "cct_drake").rglob("*.py"))
    modules = {module_name(p, root) for p in paths}
    return {module_name(p, root): imports_of(p, modules, root) for p in paths}


@functools.cache
def package_circles() -> list[list[str]]:
    """The import circles of this checkout's package (read once per test run)."""
    return circles(import_graph())


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph[node]):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return sorted(found)


def test_the_graph_reader_sees_every_kind_of_import(tmp_path):
    """Absolute, relative, ``import a.b``, in a function; not under ``TYPE_CHECKING``."""
    package = tmp_path / "cct_drake"
    (package / "sub").mkdir(parents=True)
    files = {
        "__init__.py": "",
        "a.py": "from cct_drake.sub import b\nimport cct_drake.c\n",
        "c.py": "def f():\n    from .a import x\n",
        "d.py": ("from typing import TYPE_CHECKING\n"
                 "if TYPE_CHECKING:\n    from cct_drake import a\n"),
        "sub/__init__.py": "from .b import y\n",
        "sub/b.py": "from .. import d\n",
    }
    for name, text in files.items():
        (package / name).write_text(text)
    graph = import_graph(tmp_path)
    assert graph == {"cct_drake": set(), "cct_drake.a": {"cct_drake.sub.b", "cct_drake.c"},
                     "cct_drake.c": {"cct_drake.a"}, "cct_drake.d": set(),
                     "cct_drake.sub": {"cct_drake.sub.b"}, "cct_drake.sub.b": {"cct_drake.d"}}
    assert circles(graph) == [["cct_drake.a", "cct_drake.c"]]


def test_the_package_has_no_import_circles():
    found = package_circles()
    assert found == [], "import circles: " + "; ".join(" <-> ".join(c) for c in found)


LOAD_A_CONFIG = f"""
import json, sys
import cct_drake.config
cct_drake.config.load_config({str(ROOT / "experiments" / "configs" / "dubins.yaml")!r})
print(json.dumps(sorted({{m.split(".")[1] for m in sys.modules
                         if m.split(".")[0] == "cct_drake" and "." in m}})))
"""


def test_reading_a_config_imports_neither_the_workflows_nor_the_conformal_module():
    run = subprocess.run([sys.executable, "-c", LOAD_A_CONFIG], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    loaded = set(json.loads(run.stdout.splitlines()[-1]))
    assert "config" in loaded
    assert not loaded & {"workflows", "conformal"}, sorted(loaded)


def test_the_conformal_module_reads_no_config():
    """Identities are made from config sections in the workflows and only compared in
    ``cct_drake.conformal`` (issue 23 item 3)."""
    graph = import_graph()
    reads = {module: sorted(t for t in targets if t.startswith("cct_drake.config"))
             for module, targets in graph.items() if module.startswith("cct_drake.conformal")}
    assert {m: t for m, t in reads.items() if t} == {}

"""The packages' structure, read statically with ``ast``: the cut between modules is in the
right place.

For each package (``slope_env``, ``agents``):

* no import circle among its modules (lazy, function-level imports count; imports under
  ``if TYPE_CHECKING:`` do not: they never run);
* no module that only forwards another module's names: none whose body is only imports
  (and ``__all__``), and none that imports a name from another module of the package
  without using it - except a package's ``__init__.py`` that exports a public API its
  docstring documents;
* no private name (``_x``) taken from another module of the package, neither as
  ``from a import _x`` nor as ``a._x`` on an imported module;
* ``slope_env.model`` (the physics) imports neither gymnasium nor ``slope_env.envs``.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: modules that must not import these (a module, or any module under a package)
FORBIDDEN: dict[str, tuple[str, ...]] = {
    "slope_env.model": ("gymnasium", "slope_env.envs"),
}


def _module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


@dataclass
class Module:
    """What the checker reads off one source file."""

    name: str
    path: Path
    is_package: bool
    imports: set[str] = field(default_factory=set)  # modules of the package, lazy ones too
    external: set[str] = field(default_factory=set)  # every other module imported
    problems: list[str] = field(default_factory=list)


def read_module(path: Path, modules: set[str], root: Path = ROOT) -> Module:
    """Parse ``path`` and collect its imports and its re-export / private-name problems."""
    tree = ast.parse(path.read_text())
    mod = Module(_module_name(path, root), path, path.name == "__init__.py")
    package = mod.name if mod.is_package else mod.name.rpartition(".")[0]
    skip = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If)
            and getattr(node.test, "id", getattr(node.test, "attr", None)) == "TYPE_CHECKING"
            for n in ast.walk(node)}

    def resolve(node: ast.ImportFrom) -> str:
        if not node.level:
            return node.module or ""
        base = package.split(".")
        base = base[: len(base) - (node.level - 1)]
        return ".".join(base + ([node.module] if node.module else []))

    def owner(target: str) -> str | None:
        while target and target not in modules:  # ``import a.b.c`` of a name in a.b
            target = target.rpartition(".")[0]
        return target or None

    module_aliases: dict[str, str] = {}  # local name -> module of the package it is bound to
    imported: dict[str, str] = {}  # local name -> module of the package it comes from
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                target = owner(alias.name)
                if target is None:
                    mod.external.add(alias.name)
                    continue
                if id(node) not in skip and target != mod.name:
                    mod.imports.add(target)
                if alias.asname:
                    module_aliases[alias.asname] = target
                else:  # ``import a.b`` binds ``a``: attribute chains are resolved below
                    module_aliases.setdefault(alias.name.split(".")[0], alias.name.split(".")[0])
        elif isinstance(node, ast.ImportFrom):
            source = resolve(node)
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                target = owner(sub if sub in modules else source)
                if target is None:
                    mod.external.add(source)
                    continue
                if id(node) not in skip and target != mod.name:
                    mod.imports.add(target)
                local = alias.asname or alias.name
                if sub in modules:
                    module_aliases[local] = sub
                elif target != mod.name:
                    imported[local] = target
                    if _is_private(alias.name):
                        mod.problems.append(f"{mod.name} imports the private {source}."
                                            f"{alias.name}")

    def dotted(node: ast.AST) -> str | None:
        parts = []
        while isinstance(node, ast.Attribute):
            parts.append(node.attr)
            node = node.value
        if not isinstance(node, ast.Name) or node.id not in module_aliases:
            return None
        return ".".join([module_aliases[node.id], *reversed(parts)])

    used: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            used.add(node.id)
        elif isinstance(node, ast.Attribute) and _is_private(node.attr):
            base = dotted(node.value)
            if base is not None and base in modules and base != mod.name:
                mod.problems.append(f"{mod.name} uses the private {base}.{node.attr}")

    body = [n for n in tree.body
            if not (isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant))]
    public_api = mod.is_package and ast.get_docstring(tree) is not None
    only_imports = body and all(
        isinstance(n, (ast.Import, ast.ImportFrom)) or (
            isinstance(n, ast.Assign) and all(getattr(t, "id", None) == "__all__"
                                              for t in n.targets)) for n in body)
    if only_imports and not public_api:
        mod.problems.append(f"{mod.name} only re-exports other modules' names")
    if not public_api:
        forwarded = sorted(n for n in imported if n not in used)
        if forwarded:
            mod.problems.append(f"{mod.name} imports {forwarded} without using them "
                                "(a re-export: import them from where they are defined)")
    return mod


def read_package(package: str, root: Path = ROOT) -> dict[str, Module]:
    paths = sorted((root / package).rglob("*.py"))
    names = {_module_name(p, root) for p in paths}
    return {m.name: m for m in (read_module(p, names, root) for p in paths)}


def find_circle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> list[str] | None:
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt, path + [nxt])):
                return found
        state[node] = 2
        return None

    for module in sorted(graph):
        if module not in state and (found := visit(module, [module])):
            return found
    return None


def structure_problems(package: str, root: Path = ROOT) -> list[str]:
    """Every violation of the module docstring's rules in ``package``."""
    modules = read_package(package, root)
    problems = [p for m in modules.values() for p in m.problems]
    circle = find_circle({name: m.imports for name, m in modules.items()})
    if circle:
        problems.append(f"import circle: {' -> '.join(circle)}")
    for prefix, forbidden in FORBIDDEN.items():
        for m in modules.values():
            if m.name == prefix or m.name.startswith(prefix + "."):
                for target in sorted(m.imports | m.external):
                    if any(target == f or target.startswith(f + ".") for f in forbidden):
                        problems.append(f"{m.name} imports {target}")
    return problems


@pytest.mark.parametrize("package", ["slope_env", "agents"])
def test_package_structure(package):
    problems = structure_problems(package)
    assert not problems, "\n".join(problems)


def test_the_checker_sees_what_it_checks(tmp_path):
    """The checker itself, on a planted package: each rule fires, and only where it should."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    files = {
        "__init__.py": '"""The API: f."""\nfrom pkg.a import f as f\n',
        "a.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import pkg.b\n"
                "def f():\n    from pkg import c\n    return c\n_x = 1\n",
        "b.py": "from pkg.a import _x\nimport pkg.c as c\nprint(_x, c._y)\n",
        "c.py": "import pkg.b\n_y = 2\n",
        "shim.py": "from pkg.a import f\n__all__ = ['f']\n",
        "forward.py": "from pkg.a import f\ndef g():\n    return 1\n",
    }
    for name, text in files.items():
        (pkg / name).write_text(text)
    modules = read_package("pkg", tmp_path)
    assert modules["pkg.a"].imports == {"pkg.c"}  # the lazy import counts, TYPE_CHECKING not
    assert find_circle({n: m.imports for n, m in modules.items()}) == [
        "pkg.a", "pkg.c", "pkg.b", "pkg.a"]
    problems = "\n".join(structure_problems("pkg", tmp_path))
    assert "pkg.b imports the private pkg.a._x" in problems
    assert "pkg.b uses the private pkg.c._y" in problems
    assert "pkg.shim only re-exports" in problems
    assert "pkg.forward imports ['f'] without using them" in problems
    assert "import circle" in problems
    assert "pkg imports" not in problems and "pkg only" not in problems  # a documented API


def test_the_readme_is_a_front_page_holding_the_two_commands():
    """README.md stays a front page (at most 8 KB; the rest lives in docs/) and is the
    source of the two commands: the one .ci/run calls among them."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.encode("utf-8")) <= 8 * 1024
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "bash scripts/test.sh" in ci
    for command in ("bash scripts/main.sh", "bash scripts/test.sh"):
        assert command in readme, command
    links = re.findall(r"\]\(((?:docs/|CHANGELOG)[^)#]*)", readme)
    assert links
    for link in links:
        assert (ROOT / link).exists(), link


def test_the_suites_longest_first_list_names_test_modules():
    import importlib.util

    spec = importlib.util.spec_from_file_location("suite_order", ROOT / "tests" / "conftest.py")
    order = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(order)
    missing = [p for p in order.LONGEST_FIRST if not (ROOT / p).is_file()]
    assert not missing, missing

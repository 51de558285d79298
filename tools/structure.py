#!/usr/bin/env python3
"""Print the import structure of motoprofile's packages, and its breaches.

Run from a clone (standard library only, nothing imported from the tree)::

    python tools/structure.py            # a readable report
    python tools/structure.py --json     # one JSON document on stdout
    python tools/structure.py --check    # exit 1 if a rule is broken

It reads every ``*.py`` file of the top-level packages (directories with an
``__init__.py`` next to this ``tools/`` folder, or under ``--root``; ``tests``,
``bench`` and ``tools`` are never packages here) with :mod:`ast` and reports:

- **modules** per package and sub-package;
- **cycles**: groups of modules that import each other directly or through
  others (strongly connected components of the import graph), each with one
  shortest cycle as an example;
- **private cross-package imports**: importing a module with a ``_name``
  component, or a ``_name`` object, from another top-level package
  (``from onboard.cli._common import ...`` in ``fleet``);
- **test-helper imports**: production modules importing one of
  :data:`TEST_HELPERS` (the test helpers themselves are not counted as
  importers);
- **layer breaches**: imports between top-level packages that
  :data:`LAYERS` (docs/architecture.md "Packages and what they may
  import") does not allow. ``<package>.__main__`` (``python -m onboard``)
  is an entry point that hands over to ``motoprofile.cli`` by design and is
  not checked. Also the imports inside a package that :data:`FORBIDDEN`
  names (the fleet's layering: a router never queries the database);
- **library code importing CLI code**: a module outside the command layer
  (no ``cli`` component, not ``__main__``) importing one inside it
  (``motoprofile.playback`` taking ``play_on_bus`` from
  ``onboard.cli.simulate``).

What counts as an import: every ``import`` and ``from ... import``
statement anywhere in a module (also inside functions and under
``if TYPE_CHECKING:``), resolved to the deepest module of the tree it names,
as import-linter does; importing ``a.b.c`` is not counted as importing the
``a`` and ``a.b`` packages. Imports of anything outside the tree (numpy, the
standard library) are ignored. ``lazy`` in the output marks an import inside
a function or class body (not run when the module is imported).
"""

from __future__ import annotations

import argparse
import ast
import itertools
import json
import sys
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: Directories at the root that are never production packages.
NOT_PACKAGES = frozenset({"tests", "bench", "tools", "docs", "build", "dist"})

#: Test helpers that production code must not import (issue 19). ``module`` or
#: ``module:object``. The test-only oracles live outside the packages
#: (``tests/support/testsupport``), where production code cannot import them;
#: ``onboard.testing`` keeps only test-only helpers (the ride simulator is
#: ``onboard.simulation``).
TEST_HELPERS = (
    "fleet.testing",
    "onboard.testing",
)

#: Which top-level packages each top-level package may import
#: (docs/architecture.md). A package not listed here is unconstrained.
LAYERS: dict[str, frozenset[str]] = {
    "onboard": frozenset(),
    "fleet": frozenset({"onboard"}),
    "replay": frozenset({"onboard"}),
    "motoprofile": frozenset({"onboard", "fleet", "replay"}),
}


#: Imports forbidden inside a package: (importer prefix, target prefix, the rule).
#: fleet's layering (fleet/__init__.py): cli -> app -> api -> services -> repositories -> db.
FORBIDDEN: tuple[tuple[str, str, str], ...] = (
    ("fleet.api", "fleet.repositories", "a router never queries: call a service"),
    ("fleet.services", "fleet.api", "a service knows nothing of HTTP"),
    ("fleet.repositories", "fleet.services", "a repository is below the services"),
    ("fleet.repositories", "fleet.api", "a repository knows nothing of HTTP"),
    ("fleet.db", "fleet.repositories", "the tables are below the repositories"),
)


def _under(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


@dataclass(frozen=True)
class Import:
    """One import statement's edge: ``importer`` imports ``target`` (a module of the tree)."""

    importer: str
    target: str
    names: tuple[str, ...]  # the objects taken by ``from target import ...``, else ()
    line: int
    lazy: bool  # inside a function or class body

    def where(self) -> str:
        return f"{self.importer}:{self.line}"


def find_packages(root: Path) -> list[str]:
    """The top-level packages under ``root``, sorted."""
    return sorted(
        p.name for p in root.iterdir()
        if p.is_dir() and (p / "__init__.py").is_file() and p.name not in NOT_PACKAGES
        and not p.name.startswith(".")
    )


def module_files(root: Path, packages: list[str]) -> dict[str, Path]:
    """Module name -> file for every ``.py`` file of ``packages`` (packages by ``__init__``)."""
    modules: dict[str, Path] = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            # A file in a directory without __init__.py is not importable as a module.
            if any(not (root.joinpath(*parts[:k]) / "__init__.py").is_file()
                   for k in range(1, len(parts))):
                continue
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join(parts)] = path
    return modules


def _resolve(module: str, is_package: bool, level: int, name: str | None) -> str:
    """The absolute module named by ``from <level dots><name> import`` inside ``module``."""
    if level == 0:
        return name or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join([*base, name] if name else base)


#: Suffixes of compiled (or stub-only) modules: ``from pkg import _kernel`` names one
#: of them where ``pkg/_kernel.c`` exists, not an object of ``pkg/__init__.py``.
EXTENSION_SUFFIXES = (".c", ".pyi", ".so", ".pyd")


def extension_modules(root: Path, modules: dict[str, Path]) -> set[str]:
    """Modules of the tree that have no ``.py`` file (C extensions by their source)."""
    found: set[str] = set()
    for module, path in modules.items():
        if path.name != "__init__.py":
            continue
        for other in path.parent.iterdir():
            if other.suffix in EXTENSION_SUFFIXES:
                found.add(f"{module}.{other.name.split('.', 1)[0]}")
    return found - set(modules)


def _deepest(name: str, modules: dict[str, Path] | set[str]) -> str | None:
    """The longest prefix of dotted ``name`` that is a module of the tree."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        candidate = ".".join(parts[:k])
        if candidate in modules:
            return candidate
    return None


class _Collector(ast.NodeVisitor):
    def __init__(self, module: str, is_package: bool, modules: dict[str, Path],
                 extensions: set[str]) -> None:
        self.module = module
        self.is_package = is_package
        self.modules = modules
        self.extensions = extensions
        self.depth = 0
        self.imports: list[Import] = []

    def _scoped(self, node: ast.AST) -> None:
        self.depth += 1
        self.generic_visit(node)
        self.depth -= 1

    visit_FunctionDef = visit_AsyncFunctionDef = visit_ClassDef = visit_Lambda = _scoped

    def _add(self, target: str | None, names: tuple[str, ...], line: int) -> None:
        if target is not None and target != self.module and target not in self.extensions:
            self.imports.append(Import(self.module, target, names, line, self.depth > 0))

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            self._add(_deepest(alias.name, self.modules.keys() | self.extensions), (),
                      node.lineno)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        base = _resolve(self.module, self.is_package, node.level, node.module)
        # ``from pkg import sub`` imports the module pkg.sub where it is one, else
        # the object ``sub`` of pkg: one edge per target module.
        by_target: dict[str | None, list[str]] = defaultdict(list)
        for alias in node.names:
            sub = f"{base}.{alias.name}"
            if alias.name != "*" and (sub in self.modules or sub in self.extensions):
                by_target[sub].append("")
            else:
                by_target[_deepest(base, self.modules)].append(alias.name)
        for target, names in by_target.items():
            self._add(target, tuple(n for n in names if n), node.lineno)


def collect_imports(modules: dict[str, Path], extensions: set[str]) -> list[Import]:
    """Every import of a module of the tree by a module of the tree (extensions left out)."""
    imports: list[Import] = []
    for module, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        collector = _Collector(module, path.name == "__init__.py", modules, extensions)
        collector.visit(tree)
        imports.extend(collector.imports)
    return imports


def _top(module: str) -> str:
    return module.split(".", 1)[0]


def _is_cli(module: str) -> bool:
    parts = module.split(".")
    return "cli" in parts or parts[-1] == "__main__"


def _is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components with more than one module, each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    result: list[list[str]] = []
    counter = 0
    sys.setrecursionlimit(max(10_000, sys.getrecursionlimit()))

    def visit(v: str) -> None:
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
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
                result.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(result)


def shortest_cycle(graph: dict[str, set[str]], component: list[str]) -> list[str]:
    """A shortest cycle through the first module of ``component`` (breadth first)."""
    members = set(component)
    start = component[0]
    parents: dict[str, str] = {}
    frontier = [start]
    while frontier:
        following = []
        for v in frontier:
            for w in sorted(graph.get(v, ())):
                if w not in members:
                    continue
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(parents[path[-1]])
                    return [*reversed(path), start]
                if w not in parents:
                    parents[w] = v
                    following.append(w)
        frontier = following
    return component  # not reached for a real component


def analyse(root: Path) -> dict[str, Any]:
    """The structure report of the tree at ``root`` as a JSON-ready dict."""
    packages = find_packages(root)
    modules = module_files(root, packages)
    imports = collect_imports(modules, extension_modules(root, modules))
    helper_modules = {h for h in TEST_HELPERS if ":" not in h}
    helper_objects = {tuple(h.split(":", 1)) for h in TEST_HELPERS if ":" in h}

    per_package: dict[str, int] = defaultdict(int)
    for module in modules:
        parts = module.split(".")
        # Count a module in its own package and in every enclosing one.
        owner = parts if (modules[module].name == "__init__.py") else parts[:-1]
        for k in range(1, len(owner) + 1):
            per_package[".".join(owner[:k])] += 1

    graph: dict[str, set[str]] = defaultdict(set)
    first_edge: dict[tuple[str, str], Import] = {}
    for imp in imports:
        graph[imp.importer].add(imp.target)
        # The edge shown for a cycle: a module-level import if there is one.
        key = (imp.importer, imp.target)
        if key not in first_edge or (first_edge[key].lazy and not imp.lazy):
            first_edge[key] = imp
    for module in modules:
        graph.setdefault(module, set())
    cycles: list[dict[str, Any]] = []
    for component in strongly_connected(graph):
        example = shortest_cycle(graph, component)
        edges = [first_edge[(a, b)] for a, b in itertools.pairwise(example)]
        cycles.append({
            "modules": component,
            "example": example,
            "edges": [{"importer": e.importer, "line": e.line, "target": e.target,
                       "names": list(e.names), "lazy": e.lazy} for e in edges],
        })

    private: list[dict[str, Any]] = []
    helpers: list[dict[str, Any]] = []
    layers: list[dict[str, Any]] = []
    cli: list[dict[str, Any]] = []
    for imp in imports:
        record: dict[str, Any] = {"importer": imp.importer, "line": imp.line,
                                  "target": imp.target, "names": list(imp.names),
                                  "lazy": imp.lazy}
        src, dst = _top(imp.importer), _top(imp.target)
        if src != dst:
            private_parts = [p for p in imp.target.split(".") if _is_private(p)]
            private_names = [n for n in imp.names if _is_private(n)]
            if private_parts or private_names:
                private.append({**record, "private": private_parts + private_names})
            entry_point = imp.importer.endswith(".__main__")
            if src in LAYERS and dst in LAYERS and dst not in LAYERS[src] and not entry_point:
                layers.append({**record, "rule": f"{src} may import only "
                               f"{', '.join(sorted(LAYERS[src])) or 'no other package'}"})
        for importer, target, rule in FORBIDDEN:
            if _under(imp.importer, importer) and _under(imp.target, target):
                layers.append({**record, "rule": rule})
        if _is_cli(imp.target) and not _is_cli(imp.importer):
            cli.append(record)
        importer_is_helper = imp.importer in helper_modules
        if not importer_is_helper:
            hit = [f"{imp.target}:{n}" for n in imp.names if (imp.target, n) in helper_objects]
            if imp.target in helper_modules:
                hit.insert(0, imp.target)
            if hit:
                helpers.append({**record, "helpers": hit})

    return {
        "root": str(root),
        "packages": packages,
        "modules": {name: per_package[name] for name in sorted(per_package)},
        "module_names": sorted(modules),
        "imports": len(imports),
        "test_helpers": list(TEST_HELPERS),
        "layers": {k: sorted(v) for k, v in LAYERS.items()},
        "forbidden": [list(f) for f in FORBIDDEN],
        "cycles": cycles,
        "private_cross_package_imports": private,
        "test_helper_imports": helpers,
        "layer_breaches": layers,
        "library_imports_of_cli": cli,
        "summary": {
            "modules": len(modules),
            "cycles": len(cycles),
            "modules_in_cycles": sum(len(c["modules"]) for c in cycles),
            "private_cross_package_imports": len(private),
            "test_helper_imports": len(helpers),
            "layer_breaches": len(layers),
            "library_imports_of_cli": len(cli),
        },
    }


def _edge_text(record: dict[str, Any]) -> str:
    names = record["names"]
    what = f"from {record['target']} import {', '.join(names)}" if names else \
        f"import {record['target']}"
    lazy = " (lazy)" if record["lazy"] else ""
    return f"{record['importer']}:{record['line']}  {what}{lazy}"


def render(report: dict[str, Any]) -> str:
    out: list[str] = []
    modules: dict[str, int] = report["modules"]
    out.append("modules per package")
    for name, count in modules.items():
        out.append(f"  {'  ' * name.count('.')}{name:<{40 - 2 * name.count('.')}} {count:>4}")
    summary: dict[str, int] = report["summary"]
    out.append(f"  {'total':<40} {summary['modules']:>4}")

    cycles: list[dict[str, Any]] = report["cycles"]
    out.append("")
    out.append(f"import cycles: {len(cycles)} "
               f"({summary['modules_in_cycles']} modules in them)")
    for c in cycles:
        out.append(f"  {len(c['modules'])} modules: {', '.join(c['modules'])}")
        out.append(f"    e.g. {' -> '.join(c['example'])}")
        out.extend(f"      {_edge_text(e)}" for e in c["edges"])

    for key, title in (("private_cross_package_imports", "private cross-package imports"),
                       ("test_helper_imports", "test-helper imports from production code"),
                       ("layer_breaches", "layer breaches"),
                       ("library_imports_of_cli", "library code importing CLI code")):
        records: list[dict[str, Any]] = report[key]
        out.append("")
        out.append(f"{title}: {len(records)}")
        out.extend(f"  {_edge_text(r)}" for r in records)
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Modules per package, import cycles, private cross-package imports, "
                    "test-helper imports and layer breaches of the motoprofile tree.",
    )
    parser.add_argument("--root", type=Path, default=Path(__file__).resolve().parent.parent,
                        help="the repository to read (default: the one holding this script)")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON document on stdout")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 if anything is reported under cycles, private "
                             "cross-package imports, test-helper imports, layer breaches or "
                             "library code importing CLI code")
    args = parser.parse_args(argv)
    if not args.root.is_dir():
        print(f"structure: {args.root} is not a directory", file=sys.stderr)
        return 2
    report = analyse(args.root.resolve())
    print(json.dumps(report, indent=2) if args.json else render(report))
    summary: dict[str, int] = report["summary"]
    broken = sum(v for k, v in summary.items() if k not in ("modules", "modules_in_cycles"))
    return 1 if args.check and broken else 0


if __name__ == "__main__":
    sys.exit(main())

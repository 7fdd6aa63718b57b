"""Check that imports run one way between the layers and that no file circle exists.

Layers, bottom to top: ``oracles`` < ``prefenvs`` (envs, skill model) < ``agents`` <
``prefenvs.experiments``. Every import statement counts, at module level or inside a function
(a lazy import that runs back up a layer is still a back-import). Prints each violation and
each cycle of modules; exits 1 if there is any.

Inside ``prefenvs.experiments`` a *kind* is a folder other than ``common/`` (``pebble/``,
``reward_learning/``, ``sweep/`` ...). A kind imports its own modules, ``common/`` and the
framework modules at the top (``registry``, ``runs``, ``stats`` ...), never another kind;
``common/`` imports no kind. A shim (a top-level module kept for old imports, whose docstring
starts with "Kept for old imports") is exempt: it re-exports a kind by design, and no kind or
``common/`` module may import one.

Usage: ``python tools/check_layers.py [ROOT]``.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

PACKAGES = ("oracles", "prefenvs", "agents")
EXPERIMENTS = "prefenvs.experiments"
COMMON = "common"
"""The folder of ``prefenvs.experiments`` that every kind shares."""
SHIM_MARK = "Kept for old imports"
"""How a shim's docstring starts (:func:`shims`)."""


def layer(module: str) -> int:
    """0 oracles, 1 prefenvs (envs, skill model), 2 agents, 3 prefenvs.experiments."""
    if module == "prefenvs.experiments" or module.startswith("prefenvs.experiments."):
        return 3
    return {"oracles": 0, "prefenvs": 1, "agents": 2}[module.split(".")[0]]


def module_name(path: Path, root: Path) -> str:
    """Dotted module name of a file under ``root`` (a package's ``__init__`` is the package)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path, name: str) -> set[str]:
    """Modules of the three packages that ``path`` imports (absolute names)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.add(target)
            # `from pkg import sub` imports the module pkg.sub when there is one
            found.update(f"{target}.{alias.name}" for alias in node.names)
    return {m for m in found if m.split(".")[0] in PACKAGES}


def graph(root: Path) -> dict[str, set[str]]:
    """Module -> the project modules it imports (resolved to existing modules)."""
    files = {module_name(p, root): p for pkg in PACKAGES for p in (root / pkg).rglob("*.py")}
    edges: dict[str, set[str]] = {}
    for name, path in files.items():
        targets = set()
        for target in imports_of(path, name):
            while target and target not in files:  # `from pkg.mod import name`
                target = target.rpartition(".")[0]
            if target and target != name:
                targets.add(target)
        edges[name] = targets
    return edges


def back_imports(edges: dict[str, set[str]]) -> list[tuple[str, str]]:
    """Every (importer, imported) pair whose imported module sits in a higher layer."""
    return sorted((a, b) for a, bs in edges.items() for b in bs if layer(b) > layer(a))


def kind_of(module: str, kinds: set[str]) -> str | None:
    """The folder of ``prefenvs.experiments`` that ``module`` lies in (a kind or ``common``).

    None for a module outside ``prefenvs.experiments`` or at its top (framework, shims).
    """
    parts = module.split(".")
    if parts[:2] != EXPERIMENTS.split(".") or len(parts) < 3 or parts[2] not in kinds:
        return None
    return parts[2]


def folders(root: Path) -> set[str]:
    """The folders (packages) directly under ``prefenvs/experiments``: the kinds and common."""
    top = root / "prefenvs" / "experiments"
    if not top.is_dir():
        return set()
    return {p.name for p in top.iterdir() if (p / "__init__.py").is_file()}


def shims(root: Path) -> set[str]:
    """Top-level ``prefenvs.experiments`` modules kept for old imports (see :data:`SHIM_MARK`)."""
    top = root / "prefenvs" / "experiments"
    found = set()
    for path in top.glob("*.py") if top.is_dir() else ():
        doc = ast.get_docstring(ast.parse(path.read_text(), str(path))) or ""
        if doc.startswith(SHIM_MARK):
            found.add(f"{EXPERIMENTS}.{path.stem}")
    return found


def kind_imports(edges: dict[str, set[str]], kinds: set[str], shim_modules: set[str] = frozenset()
                 ) -> list[tuple[str, str]]:
    """Every (importer, imported) pair where a kind imports another kind or a shim.

    ``common`` counts as a kind that no kind's rule forbids: it may import neither a kind nor
    a shim, and every kind may import it.
    """
    bad = []
    for a, bs in edges.items():
        mine = kind_of(a, kinds)
        if mine is None:
            continue  # the framework and the shims
        for b in bs:
            theirs = kind_of(b, kinds)
            if b in shim_modules or (theirs not in (None, COMMON, mine)):
                bad.append((a, b))
    return sorted(bad)


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan).

    A package's ``__init__`` re-exporting its own submodules is not a circle, so package ->
    submodule edges are left out.
    """
    pruned = {a: {b for b in bs if not b.startswith(a + ".")} for a, bs in edges.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in pruned.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10_000)
    for v in sorted(pruned):
        if v not in index:
            visit(v)
    return out


def main(argv: list[str]) -> int:
    """Print the violations under ``argv[1]`` (default: the project root); 1 if any."""
    root = Path(argv[1]) if len(argv) > 1 else Path(__file__).resolve().parents[1]
    edges = graph(root)
    bad = back_imports(edges)
    circles = cycles(edges)
    kinds = folders(root)
    across = kind_imports(edges, kinds, shims(root))
    for a, b in bad:
        print(f"back-import: {a} (layer {layer(a)}) imports {b} (layer {layer(b)})")
    for comp in circles:
        print("file circle: " + " <-> ".join(comp))
    for a, b in across:
        print(f"kind import: {a} (kind {kind_of(a, kinds)}) imports {b}: a kind imports its own "
              "modules, common/ and the framework modules only")
    print(f"{len(edges)} modules, {sum(map(len, edges.values()))} imports: "
          f"{len(bad)} back-imports, {len(circles)} circles, {len(across)} imports across kinds")
    return 1 if bad or circles or across else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

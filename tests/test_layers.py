"""The package's modules import one way (issue 15): no import cycle among them, counting the
imports inside functions too (they hid bag <-> experiments.runs, corridor <-> corridor_figures,
sweep <-> sweep_backends and cli <-> ros.cli)."""
from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "forceguide"


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(name: str, path: Path, modules) -> set[str]:
    """The package's modules that ``name`` imports anywhere in its source (``from X import m``
    is an import of the module X.m when there is one, else of X)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for a in node.names:
                sub = f"{target}.{a.name}"
                found.add(sub if sub in modules or a.name == "_core" else target)
    return {m for m in found if m in modules and m != name}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle_among_the_packages_modules():
    modules = _modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    assert graph["forceguide.bag"] >= {"forceguide.contract"}  # the analysis sees imports
    assert _cycles(graph) == []


#: Modules still over the ~400 lines of issue 15, at their size now: they may shrink, not grow,
#: and no other module may pass 400. (sim/loop.py and sim/platform.py are the Python loop that
#: the native simulation loop of issue 14 replaces.)
LONG_MODULES: dict[str, int] = {}


def test_no_module_grows_past_400_lines():
    sizes = {str(p.relative_to(PACKAGE)): len(p.read_text(encoding="utf-8").splitlines())
             for p in PACKAGE.rglob("*.py")}
    too_long = {name: n for name, n in sizes.items() if n > LONG_MODULES.get(name, 400)}
    assert too_long == {}
    assert set(LONG_MODULES) <= set(sizes)  # a module split or renamed: take it off the list


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_controller_module_carries_no_benchmark_and_the_bench_module_times_the_core():
    """Issue 15: the benchmark workload lives in forceguide._bench, not in the _core a controller
    imports; the bench module takes the core's own parameter type and times real work."""
    from forceguide import _bench, _core
    from forceguide.config import load_config

    assert not [name for name in dir(_core) if "bench" in name or "workload" in name]
    params = load_config().to_params()
    frames = _bench.frames(params, 300, 1e-3)
    assert frames.shape == (300, 12)
    assert abs(frames[-1, 0:4]).max() > 0.1  # the workload pushes: torques on the wheels
    assert _bench.controller_ns(params, 200, 3) > 0.0
    ns, candidates = _bench.plan_ns(3)
    assert ns > 0.0 and candidates > 0

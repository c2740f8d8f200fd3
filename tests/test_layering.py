"""The simulator imports nothing of the analysis, the imaging, the figures or the sweeps;
the figures are drawn in one package (flagellum.viz).

A run needs the rod, the fluid, the driving, the solver, the state, the store and the
configuration; what is done with a run afterwards (analysis, imaging, figures, sweeps)
builds on the simulator, never the other way round. The graph is the one of
``test_import_graph`` (imports inside functions included), followed transitively: a
simulator module that imports a helper which imports ``flagellum.analysis`` breaks the
layering as surely as a direct import.
"""

from __future__ import annotations

from test_import_graph import import_graph

#: the simulator: every module under these names
SIMULATOR = ("flagellum.solver", "flagellum.rod", "flagellum.hydro", "flagellum.driving",
             "flagellum.forces", "flagellum.state", "flagellum.pose", "flagellum.simulation",
             "flagellum.problem", "flagellum.registry", "flagellum.rotations",
             "flagellum.stops", "flagellum.blas_threads", "flagellum.cosserat",
             "flagellum.planar", "flagellum.stability")
#: what builds on it
ABOVE = ("flagellum.analysis", "flagellum.imaging", "flagellum.viz", "flagellum.sweep",
         "flagellum.cli")


def _under(module: str, prefixes: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


def reachable(graph: dict[str, set[str]], start: str) -> dict[str, str]:
    """Every module ``start`` imports, directly or not: module -> the module importing it."""
    via: dict[str, str] = {}
    todo = [start]
    while todo:
        here = todo.pop()
        for nxt in sorted(graph.get(here, ())):
            if nxt not in via and nxt != start:
                via[nxt] = here
                todo.append(nxt)
    return via


def layering_violations(graph: dict[str, set[str]]) -> list[str]:
    """``"simulator module -> ... -> module above"`` for every simulator module that
    reaches a module of :data:`ABOVE`."""
    found = []
    for module in sorted(graph):
        if not _under(module, SIMULATOR):
            continue
        via = reachable(graph, module)
        for target in sorted(via):
            if _under(target, ABOVE):
                chain = [target]
                while chain[-1] != module:
                    chain.append(via[chain[-1]] if chain[-1] in via else module)
                found.append(" -> ".join(reversed(chain)))
                break
    return found


def test_the_simulator_imports_nothing_above_it():
    assert layering_violations(import_graph()) == []


def test_the_check_sees_an_indirect_import():
    graph = import_graph()
    graph["flagellum.rotations"] = set(graph["flagellum.rotations"]) | {
        "flagellum.analysis.geometry"}
    found = layering_violations(graph)
    assert any(v.startswith("flagellum.simulation -> ") and "flagellum.rotations" in v
               and v.endswith("flagellum.analysis.geometry") for v in found)


def matplotlib_outside_viz(root) -> list[str]:
    """The modules outside ``flagellum/viz/`` whose source imports matplotlib."""
    import re

    found = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        if rel.startswith("viz/"):
            continue
        if re.search(r"^\s*(import|from)\s+matplotlib", path.read_text(), flags=re.M):
            found.append(rel)
    return found


def test_every_figure_is_drawn_in_viz(tmp_path):
    """Figures live in one package: nothing outside flagellum.viz imports matplotlib (and
    the check sees one that does)."""
    from pathlib import Path

    import flagellum

    root = Path(flagellum.__file__).parent
    assert matplotlib_outside_viz(root) == []
    (tmp_path / "viz").mkdir()
    (tmp_path / "viz" / "ok.py").write_text("import matplotlib\n")
    (tmp_path / "sweep.py").write_text("def f():\n    from matplotlib.figure import Figure\n")
    assert matplotlib_outside_viz(tmp_path) == ["sweep.py"]

"""The architecture as tests: no import cycle, layers import downwards only, and no module
outside the laws package asks a law which model it is.

The layers, top to bottom (a module may import its own layer and those below):

    cli -> testing -> report -> studies -> verify -> timestep.evidence -> sweep -> analysis
        -> engines -> plan, timestep -> elastic.inversion -> elastic -> setup -> rundir.reader
        -> scene
        -> laws, integrators, rundir, converters, jinja, errors, progress, plotting

(elastic sits below plan: material constants become Hooke constants through its force law;
the photoelastic inversion, ``elastic.inversion``, sits on the disk solution and the images it
fits, and the rest of elastic never needs it.
``timestep.evidence`` is the part of the timestep package that runs simulations to show where
each method breaks; the bounds themselves, ``timestep``, sit below the engines. Every page
lives in ``report``, above what it shows; a study takes its page writer as an argument.  The
run-directory reader, ``rundir.reader``, sits above the scene: ``Run.scene`` is a ``Scene``;
the format, the manifest and the lifecycle are below everything.  Inside ``studies``, the
Couette study's parts are ranked too: ``design`` (options, groups) and ``analysis`` (one
run's numbers, on a worker) at the bottom, ``results`` (the study's numbers from the
analyses) above them, ``runs`` (Dask: submits, continues, analyses, computes the results)
on top; the analyses it uses -- ``analysis.regime``, ``analysis.stationarity``,
``analysis.transition`` -- are in ``analysis``, below every study.)
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "lammpsgran"

# rank of each top-level part of the package: imports may only go to an equal or lower rank
RANK = {
    "cli": 10, "testing": 9, "report": 8, "studies": 7.5, "verify": 7, "timestep.evidence": 6.8,
    "studies.couette": 7.45, "studies.couette.runs": 7.4, "studies.couette.results": 7.3,
    "studies.couette.design": 7.2, "studies.couette.analysis": 7.2,
    "sweep": 6.5, "analysis": 6, "engines": 5, "plan": 4, "timestep": 4,
    "elastic.inversion": 3.5, "elastic": 3,
    "setup": 2, "rundir.reader": 1.5, "scene": 1, "jinja": 0, "rundir": 0, "laws": 0, "integrators": 0, "errors": 0,
    "progress": 0, "plotting": 0, "data": 0, "_version": 0, "converters": 0,
    "__init__": 11, "__main__": 11,
}


def _modules() -> dict[str, Path]:
    mods = {}
    for f in PKG.rglob("*.py"):
        rel = f.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = f
    return mods


def _imports(path: Path, here: str, is_pkg: bool, mods: dict) -> set[str]:
    """Modules of the package that ``path`` imports, at module level or inside functions."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = here.split(".")
                parts = parts if is_pkg else parts[:-1]
                parts = parts[: len(parts) - (node.level - 1)]
                base = ".".join(parts + ([base] if base else []))
            # `from pkg import submodule` depends on the submodule, not on pkg's __init__
            subs = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in mods]
            names = subs if len(subs) == len(node.names) else [base] + subs
        for name in names:
            while name and name not in mods:
                name = name.rpartition(".")[0]
            if name and name != here:
                out.add(name)
    return out


def _graph():
    mods = _modules()
    return {m: _imports(p, m, p.name == "__init__.py", mods) for m, p in mods.items()}


def _part(module: str) -> str:
    """The layer a module belongs to: its top-level part, or a sub-part that RANK names."""
    parts = module.split(".")
    for depth in (4, 3):           # the longest sub-part that RANK names
        if len(parts) >= depth and ".".join(parts[1:depth]) in RANK:
            return ".".join(parts[1:depth])
    return parts[1] if len(parts) > 1 else "__init__"


def test_no_import_cycles():
    """Lazy imports inside functions count too: a cycle through them is still a cycle of
    concepts."""
    graph = _graph()
    cycles, state = [], {}

    def visit(m, stack):
        state[m] = 1
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if state.get(d) == 1:
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d, stack)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [])
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def test_layers_import_downwards_only():
    bad = []
    for m, deps in _graph().items():
        if m == "lammpsgran":
            continue
        for d in deps:
            assert d != "lammpsgran", (f"{m} imports the package root, the facade above every "
                                       "layer; import the module that owns the name")
            if RANK[_part(d)] > RANK[_part(m)]:
                bad.append(f"{m} -> {d}")
    assert not bad, "imports that go up a layer:\n" + "\n".join(sorted(bad))


def test_every_part_of_the_package_has_a_layer():
    unknown = sorted({_part(m) for m in _modules()} - set(RANK))
    assert not unknown, f"add these to RANK with their layer: {unknown}"


# ``model == "x"``, ``law.model in ("x", ...)``, ``m["law"]["model"] == "x"``,
# ``m.get("law", {}).get("model") != "x"``
MODEL_COMPARISON = re.compile(
    r"""\bmodel["']?\s*[)\]]*\s*(==|!=|\bin\b|\bnot in\b)\s*[("']""")


def test_the_model_name_pattern_sees_every_form():
    for line in ('model == "hooke"', 'm["law"]["model"] == "lennard-jones"',
                 'm.get("law", {}).get("model") != "lennard-jones"', "law.model in ('a', 'b')"):
        assert MODEL_COMPARISON.search(line), line
    assert not MODEL_COMPARISON.search('model = "hooke"')


@pytest.mark.parametrize("path", sorted(p for p in PKG.rglob("*.py")
                                         if "laws" not in p.relative_to(PKG).parts),
                         ids=lambda p: str(p.relative_to(PKG)))
def test_only_the_laws_know_model_names(path):
    """``model == "hooke"`` outside lammpsgran/laws/ means a law's behaviour leaked out."""
    hits = [f"{path.name}:{k}: {line.strip()}"
            for k, line in enumerate(path.read_text().splitlines(), 1)
            if MODEL_COMPARISON.search(line)]
    assert not hits, "ask the law instead:\n" + "\n".join(hits)


# ------------------------------------------------- engines and integrators: capabilities
#: ``engine == "lammps"``, ``integrator in ("midpoint", ...)``, ``"numpy" != kind`` ...
NAME_COMPARISON = re.compile(
    r"""\b(engine|integrator|integ|scheme)\w*\s*(==|!=|\bin\b|\bnot in\b)\s*[("']"""
    r"""|(==|!=)\s*["'](lammps|numpy|velocity-verlet|leapfrog|midpoint|predictor-corrector)["']"""
    r"""|["'](lammps|numpy|velocity-verlet|leapfrog|midpoint|predictor-corrector)["']\s*(==|!=)"""
    r"""|choices\s*=\s*\(\s*["']lammps""")
#: the default integrator spelt as a value (its home: lammpsgran/integrators/)
DEFAULT_LITERAL = re.compile(r"""["']velocity-verlet["']""")


def _package_files():
    return sorted(PKG.rglob("*.py"))


@pytest.mark.parametrize("path", _package_files(), ids=lambda p: str(p.relative_to(PKG)))
def test_code_asks_engines_and_integrators_their_capabilities(path):
    """``engine == "lammps"`` or ``integrator == "midpoint"`` means a capability leaked out of
    the engine class (``engine_class(name).runs(integrator)``, ``.mpi``, ``.checkpoint_kind``)
    or out of the integrator's file (``integrators.integrator(name).law_bound``...)."""
    rel = str(path.relative_to(PKG))
    hits = [f"{rel}:{k}: {line.strip()}"
            for k, line in enumerate(path.read_text().splitlines(), 1)
            if NAME_COMPARISON.search(line)]
    assert not hits, "ask the engine class or the integrator instead:\n" + "\n".join(hits)


def test_the_default_integrator_is_named_in_one_place():
    """``"velocity-verlet"`` as a value lives in the integrators package alone; everything
    else says ``integrators.DEFAULT``."""
    hits = [f"{p.relative_to(PKG)}:{k}: {line.strip()}"
            for p in _package_files() if "integrators" not in p.relative_to(PKG).parts
            for k, line in enumerate(p.read_text().splitlines(), 1)
            if DEFAULT_LITERAL.search(line)]
    assert not hits, "use lammpsgran.integrators.DEFAULT:\n" + "\n".join(hits)


def test_the_regexes_catch_what_they_guard():
    for line in ('if engine == "lammps":', "if integrator in ('midpoint', 'x'):",
                 'x = 1 if "numpy" != eng else 2', 'q.add_argument("--engine", '
                 'choices=("lammps", "numpy"))', 'if integ == "midpoint" and g > 0:'):
        assert NAME_COMPARISON.search(line), line
    for line in ('engine_class(engine).runs(integrator)', 'if kn == 0:',
                 'integrator: str = DEFAULT'):
        assert not NAME_COMPARISON.search(line), line
    assert DEFAULT_LITERAL.search('integrator: str = "velocity-verlet"')


# ------------------------------------------------- laws and engines: the homes of issue 29
#: the family flag that dozens of branches once tested (``law.granular``, ``is_granular``,
#: ``GranularLaw``, ``GRANULAR_MODELS``): a name comparison in disguise
FAMILY_FLAG = re.compile(r"\b(is_granular\w*|GranularLaw|GRANULAR_MODELS|\w+\.granular\b)")
#: an engine's own files: LAMMPS's deck, data file, log and checkpoint parts (``forces.*.dump``;
#: not the inversion's table ``forces.csv``), the NumPy engine's state
ENGINE_FILES = re.compile(r"""["'`](in\.lammps|atoms\.data|log\.lammps|restart\.|forces\.(?!csv\b)|"""
                          r"""state\.)|\bin\.lammps\b|\batoms\.data\b|\blog\.lammps\b""")


def test_the_family_flag_pattern_sees_what_it_guards():
    for line in ("if law.granular:", "law.is_granular", "class X(GranularLaw):",
                 "GRANULAR_MODELS", "model.granular and x"):
        assert FAMILY_FLAG.search(line), line
    assert not FAMILY_FLAG.search("from lammpsgran.laws.contact import kinematics")
    assert ENGINE_FILES.search('DECK = "in.lammps"') and ENGINE_FILES.search("'restart.'")
    assert not ENGINE_FILES.search("lammpsgran.engines.lammps.deck")
    assert ENGINE_FILES.search('"forces.*.dump"') and not ENGINE_FILES.search('"forces.csv"')


@pytest.mark.parametrize("path", _package_files(), ids=lambda p: str(p.relative_to(PKG)))
def test_no_law_family_flag(path):
    """Code asks a law its capabilities (``touching``, ``rotates``, ``history``...)."""
    hits = [f"{path.relative_to(PKG)}:{k}: {line.strip()}"
            for k, line in enumerate(path.read_text().splitlines(), 1)
            if FAMILY_FLAG.search(line)]
    assert not hits, "ask the law a capability instead:\n" + "\n".join(hits)


@pytest.mark.parametrize("path", [p for p in _package_files()
                                  if p.relative_to(PKG).parts[0] not in ("engines", "cli")],
                         ids=lambda p: str(p.relative_to(PKG)))
def test_engine_file_names_live_in_the_engines(path):
    """Only the engines (and the commands named after LAMMPS's files: ``deck``, ``lmp``)
    name an engine's files; the run directory, the plan, the analyses and the pages ask the
    engine (``Engine.write_inputs``, ``artifacts``, ``checkpoint_parts``)."""
    hits = [f"{path.relative_to(PKG)}:{k}: {line.strip()}"
            for k, line in enumerate(path.read_text().splitlines(), 1)
            if ENGINE_FILES.search(line)]
    assert not hits, "ask the engine instead:\n" + "\n".join(hits)


def test_laws_hold_physics_only():
    """No LAMMPS in the laws: their renderings are lammpsgran/engines/lammps/styles.py's."""
    hits = [f"{p.relative_to(PKG)}:{k}: {line.strip()}"
            for p in (PKG / "laws").rglob("*.py")
            for k, line in enumerate(p.read_text().splitlines(), 1)
            if re.search(r"\bdef lammps_|pair_style|pair_coeff|lammps_plugin", line)]
    assert not hits, "\n".join(hits)

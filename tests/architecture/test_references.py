"""What the README, the docs pages and the docstrings point a reader to exists: every dotted
``lammpsgran.`` name imports and resolves, every repository path is a file or directory of
the repository (issue 18: about 20 of them named modules, packages and test files that had
moved or gone: ``reference_engine/``, ``contact.py``, ``analysis.stability``,
``lammpsgran.system``, ``tests/test_resume.py``...).

Paths are recognised by their first component (a top-level directory of the repository or
a part of the package, e.g. ``tests/...``, ``engines/lammps/checkpoint.py``) or as file
names ending in ``.py`` or ``.j2``; a component in capitals is a placeholder (``RUNDIR``,
``templates/TEMPLATE``) and matches anything.
"""

from __future__ import annotations

import ast
import fnmatch
import importlib
import re
from functools import lru_cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PKG = ROOT / "lammpsgran"

#: paths that exist, but not in a source checkout
ELSEWHERE = {
    "lammpsgran/_templates": "the wheel's copy of templates/ (setup.py's package_dir)",
    # a user's project, as the tutorial's "Testing your own scenes" and lammpsgran.testing
    # describe it (make test builds it in a temporary directory)
    "tests/test_hopper.py": "the testing tutorial's example test file, in a user's project",
    "tests/test_x.py": "a user's test file (lammpsgran.testing.baseline)",
    "tests/baselines": "a user's baselines directory (lammpsgran.testing.baseline)",
    "lammpsgran/integrators/forward_euler.py": "the how-to page's worked example of a new "
                                               "integrator (tests/integrators/test_registry.py "
                                               "executes it)",
    "restitution_spring.py": "the how-to page's worked example of a new contact law, a module of "
                             "the user's project (tests/laws/test_laws.py executes it)",
    "tests/baselines/hopper.json": "the testing tutorial's baseline, in a user's project",
    "docs/_build/html": "the built site (make docs)",
    "docs/_build/html/index.html": "the built site's front page (make docs)",
    "docs/_generated": "the tables docs/_ext/generate.py writes at build time",
}

_DOTTED = re.compile(r"(?<![\w./-])lammpsgran(?:\.[A-Za-z_]\w*)+")
_TOP = ("lammpsgran", "tests", "bench", "templates", "reference", "docs",
        *sorted(p.name for p in PKG.iterdir() if p.is_dir() and not p.name.startswith("_")))
_PATH = re.compile(r"(?<![\w./$~-])(?:(?:%s)/[\w.*/-]*|[\w*-]+(?:\.[\w*-]+)*\.(?:py|j2)\b)"
                   % "|".join(map(re.escape, _TOP)))


@lru_cache(maxsize=1)
def _texts() -> tuple[tuple[str, str], ...]:
    """(where, text) of the README, of every page of the docs site and of every module, class
    and function docstring."""
    out = [("README.md", (ROOT / "README.md").read_text())]
    # a page's links to other pages ({doc}`reference/api`, [..](../howto/resume.md)) are the
    # build's to check (make docs fails on a broken one), not repository paths
    page_links = re.compile(r"\{doc\}`[^`]*`|\]\([^)]*\.md(?:#[^)]*)?\)|```\{toctree\}.*?```",
                            re.S)
    out += [(str(p.relative_to(ROOT)), page_links.sub("", p.read_text()))
            for p in sorted((ROOT / "docs").rglob("*.md"))
            if "_build" not in p.parts and "_generated" not in p.parts]
    for f in sorted(PKG.rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef,
                                 ast.AsyncFunctionDef)):
                doc = ast.get_docstring(node, clean=False)
                if doc:
                    out.append((f"{f.relative_to(ROOT)}:{getattr(node, 'lineno', 1)}", doc))
    return tuple(out)


def _mentions(pattern: re.Pattern) -> dict[str, list[str]]:
    found: dict[str, list[str]] = {}
    for where, text in _texts():
        for m in pattern.finditer(text):
            found.setdefault(m.group(0).rstrip(".,:;"), []).append(where)
    return found


def _resolves(name: str) -> bool:
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for attr in parts[k:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


@lru_cache(maxsize=1)
def _file_names() -> frozenset[str]:
    """The name of every file of the repository (hidden directories, .venv, left out)."""
    names = set()
    for top in _TOP[:6]:
        for p in (ROOT / top).rglob("*"):
            names.add(p.name)
    return frozenset(names | {p.name for p in ROOT.iterdir()})


def _exists(path: str) -> bool:
    pattern = "/".join("*" if part.isupper() else part
                       for part in path.rstrip("/").split("/"))
    if "/" not in pattern:                   # a file name: anywhere in the repository
        return any(fnmatch.fnmatchcase(n, pattern) for n in _file_names())
    return any(any(base.glob(pattern)) for base in (ROOT, PKG))


def test_the_parsers_see_what_they_must():
    """The patterns find both kinds of mention (a check that finds nothing passes always)."""
    names, paths = _mentions(_DOTTED), _mentions(_PATH)
    assert "lammpsgran.open_run" in names and len(names) > 50
    assert "tests/engines/test_resume.py" in paths and "cells.py" in paths
    assert not _resolves("lammpsgran.system.System")
    assert not _resolves("lammpsgran.run.Run")          # a function has no attribute Run
    assert not _exists("lammpsgran/reference_engine/") and not _exists("reference_engine.py")
    assert _exists("templates/TEMPLATE") and not _exists("tests/test_schema.py")


def test_every_dotted_lammpsgran_name_resolves():
    stale = {n: w for n, w in _mentions(_DOTTED).items() if not _resolves(n)}
    assert not stale, "\n".join(f"{n}  (in {', '.join(sorted(set(w)))})"
                                for n, w in sorted(stale.items()))


def test_every_repository_path_exists():
    stale = {p: w for p, w in _mentions(_PATH).items()
             if p.rstrip("/") not in ELSEWHERE and not _exists(p)}
    assert not stale, "\n".join(f"{p}  (in {', '.join(sorted(set(w)))})"
                                for p, w in sorted(stale.items()))

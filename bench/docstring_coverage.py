"""Docstring coverage of lammpsgran's public API, read from the source (nothing imported).

Public means: a module none of whose dotted parts starts with ``_`` (``__init__`` and
``__main__`` count as their package), and in it a top-level function, a class, or a method of
a public class whose name does not start with ``_``.  Properties count as methods.  Nested
functions and overloads' stubs are not counted.

    python bench/docstring_coverage.py             # totals, then the modules missing most
    python bench/docstring_coverage.py --json      # the same as JSON
    python bench/docstring_coverage.py --missing   # every public name without a docstring
    python bench/docstring_coverage.py --inherited # also count a method an API page shows
                                                   # with its base class's docstring (imports)

Issue 32 counted 289 of 907 undocumented (its own count, a little older); this script's
figures before and after the docs branch are in that branch's commit messages.
"""
from __future__ import annotations

import argparse
import ast
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "lammpsgran"


def public_module(path: Path) -> str | None:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] in ("__init__", "__main__"):
        parts = parts[:-1] if parts[-1] == "__init__" else parts
    if any(p.startswith("_") and p not in ("__main__",) for p in parts):
        return None
    return ".".join(parts)


def names(tree: ast.Module):
    """(qualified name, kind, has docstring) of every public definition of one module."""
    funcs = (ast.FunctionDef, ast.AsyncFunctionDef)
    for node in tree.body:
        if isinstance(node, funcs) and not node.name.startswith("_"):
            yield node.name, "function", ast.get_docstring(node) is not None
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            yield node.name, "class", ast.get_docstring(node) is not None
            for sub in node.body:
                if isinstance(sub, funcs) and not sub.name.startswith("_"):
                    if any(isinstance(d, ast.Attribute) and d.attr == "setter"
                           for d in sub.decorator_list):
                        continue
                    yield f"{node.name}.{sub.name}", "method", ast.get_docstring(sub) is not None


def measure():
    rows = []
    for path in sorted(PACKAGE.rglob("*.py")):
        mod = public_module(path)
        if mod is None:
            continue
        tree = ast.parse(path.read_text(), str(path))
        for name, kind, documented in names(tree):
            rows.append({"module": mod, "name": name, "kind": kind, "documented": documented})
    return rows


def inherit(rows) -> None:
    """Mark documented the methods whose docstring comes from a base class."""
    import importlib
    import inspect
    import sys
    sys.path.insert(0, str(ROOT))
    for r in rows:
        if r["documented"] or r["kind"] != "method":
            continue
        try:
            cls_name, meth = r["name"].split(".")
            cls = getattr(importlib.import_module(r["module"]), cls_name)
            attr = inspect.getattr_static(cls, meth)
            attr = getattr(attr, "fget", attr)
            attr = getattr(attr, "__func__", attr)
            for base in cls.__mro__[1:]:
                b = base.__dict__.get(meth)
                b = getattr(b, "fget", b)
                b = getattr(b, "__func__", b)
                if b is not None and getattr(b, "__doc__", None):
                    r["documented"] = True
                    break
        except Exception:   # noqa: BLE001 - a module that does not import: counted as is
            continue


def summary(rows):
    out = {}
    for kinds, label in ((("function", "method"), "functions and methods"),
                         (("class",), "classes"),
                         (("module",), "modules")):
        sel = [r for r in rows if r["kind"] in kinds]
        out[label] = {"public": len(sel), "documented": sum(r["documented"] for r in sel),
                      "missing": sum(not r["documented"] for r in sel)}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--missing", action="store_true", help="list every undocumented name")
    ap.add_argument("--inherited", action="store_true",
                    help="a method without a docstring of its own counts when it inherits one "
                         "(as autodoc shows it); imports the package")
    args = ap.parse_args(argv)
    rows = measure()
    if args.inherited:
        inherit(rows)
    mods = []
    for path in sorted(PACKAGE.rglob("*.py")):
        mod = public_module(path)
        if mod is not None:
            doc = ast.get_docstring(ast.parse(path.read_text()))
            mods.append({"module": mod, "name": mod, "kind": "module", "documented": doc is not None})
    rows += mods
    s = summary(rows)
    if args.json:
        print(json.dumps(s, indent=1))
        return
    if args.missing:
        for r in rows:
            if not r["documented"]:
                print(f"{r['module']}.{r['name'] if r['kind'] != 'module' else ''}  ({r['kind']})")
        return
    for label, v in s.items():
        pct = 100 * v["documented"] / max(v["public"], 1)
        print(f"{label:22s} {v['documented']:5d} of {v['public']:5d} documented "
              f"({pct:.1f}%), {v['missing']} missing")
    by_mod = {}
    for r in rows:
        if r["kind"] in ("function", "method") and not r["documented"]:
            by_mod[r["module"]] = by_mod.get(r["module"], 0) + 1
    print("\nmodules missing most (functions and methods):")
    for mod, n in sorted(by_mod.items(), key=lambda kv: -kv[1])[:12]:
        print(f"  {n:4d}  {mod}")


if __name__ == "__main__":
    main()

"""The package's shape in numbers: lines, the largest modules and functions, how many
functions are long or branchy.  Not a speed benchmark: the figures issue 33 asks for before
and after a reshaping, from any checkout::

    python bench/code_stats.py                 # this checkout's lammpsgran/
    python bench/code_stats.py --json          # the same as JSON
    git stash; python bench/code_stats.py; git stash pop     # or any other tree: PATH

Complexity is McCabe's (1 + one per decision: ``if``/``elif``, ``for``, ``while``, each
``except``, ``with``, each extra operand of ``and``/``or``, each ``if`` of a comprehension,
``match`` cases, conditional expressions, ``assert``), counted per function with nested
functions counted apart, as flake8's mccabe plugin does.  Lines are physical lines of the
function's source, decorators and docstring included.
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
from pathlib import Path

LONG = 60          # lines: a function over this is "long"
COMPLEX = 20       # McCabe complexity over this is "branchy"


class _Complexity(ast.NodeVisitor):
    def __init__(self):
        self.n = 1

    def _inc(self, node, k=1):
        self.n += k
        self.generic_visit(node)

    visit_If = visit_For = visit_AsyncFor = visit_While = visit_IfExp = _inc
    visit_With = visit_AsyncWith = visit_Assert = _inc

    def visit_Try(self, node):
        self._inc(node, len(node.handlers) + bool(node.orelse))

    visit_TryStar = visit_Try

    def visit_BoolOp(self, node):
        self._inc(node, len(node.values) - 1)

    def visit_comprehension(self, node):
        self._inc(node, 1 + len(node.ifs))

    def visit_Match(self, node):
        self._inc(node, len(node.cases))

    def visit_FunctionDef(self, node):    # a nested function is counted on its own
        pass

    visit_AsyncFunctionDef = visit_Lambda = visit_ClassDef = visit_FunctionDef


def complexity(fn: ast.AST) -> int:
    c = _Complexity()
    for stmt in fn.body:
        c.visit(stmt)
    return c.n


def functions(tree: ast.AST, prefix: str = ""):
    """(qualified name, node) of every function and method, nested ones included."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            name = f"{prefix}{node.name}"
            yield name, node
            yield from functions(node, name + ".")
        elif isinstance(node, ast.ClassDef):
            yield from functions(node, f"{prefix}{node.name}.")


def stats(pkg: Path) -> dict:
    modules, funcs = [], []
    for path in sorted(pkg.rglob("*.py")):
        text = path.read_text()
        rel = str(path.relative_to(pkg.parent))
        modules.append({"module": rel, "lines": len(text.splitlines())})
        tree = ast.parse(text)
        for name, node in functions(tree):
            start = min([node.lineno] + [d.lineno for d in node.decorator_list])
            funcs.append({"function": f"{rel}:{name}", "lines": node.end_lineno - start + 1,
                          "complexity": complexity(node)})
    return {
        "package": str(pkg),
        "modules": len(modules),
        "lines": sum(m["lines"] for m in modules),
        "functions": len(funcs),
        f"functions_over_{LONG}_lines": sum(f["lines"] > LONG for f in funcs),
        f"functions_over_complexity_{COMPLEX}": sum(f["complexity"] > COMPLEX for f in funcs),
        "largest_modules": sorted(modules, key=lambda m: -m["lines"])[:10],
        "longest_functions": sorted(funcs, key=lambda f: -f["lines"])[:10],
        "most_complex_functions": sorted(funcs, key=lambda f: -f["complexity"])[:10],
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("path", nargs="?", default=str(Path(__file__).resolve().parents[1]
                                                  / "lammpsgran"), help="the package folder")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    s = stats(Path(a.path))
    if a.json:
        print(json.dumps(s, indent=1))
        return 0
    print(f"{s['package']}: {s['modules']} modules, {s['lines']} lines, {s['functions']} "
          f"functions; {s[f'functions_over_{LONG}_lines']} over {LONG} lines, "
          f"{s[f'functions_over_complexity_{COMPLEX}']} over complexity {COMPLEX}")
    for title, key, col in (("largest modules", "largest_modules", "lines"),
                            ("longest functions", "longest_functions", "lines"),
                            ("most complex functions", "most_complex_functions", "complexity")):
        print(f"\n{title}:")
        for row in s[key]:
            name = row.get("module") or row["function"]
            print(f"  {row[col]:5d}  {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The site's own Sphinx extension.

1. Cross-references the way the docstrings write them.  The docstrings name objects as a
   reader of the source would: a class by its short name where the module imports it
   (``:class:`SceneError```), a re-exported name by the package that exports it
   (``:class:`lammpsgran.laws.Pair```), where Sphinx knows each object only by the module
   that defines it.  On a missing reference this resolves the target to the one documented
   object it denotes: by importing it (``lammpsgran.laws.Pair`` is
   ``lammpsgran.laws.base.Pair``), by looking the name up in the referring module's
   namespace, or by the unique documented object with that name.  A name that denotes no
   documented object, or several, stays a nitpicky warning, so ``make docs`` still fails on
   a broken reference (``tests/docs/test_build.py`` checks that it does).
2. The generated pages: :mod:`generate` writes docs/_generated/*.md (the evidence tables
   from lammpsgran/data/*.json and reference/, the gallery) at the start of every build.
"""
from __future__ import annotations

import importlib
import inspect
import re

import generate


def _import(dotted: str):
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except Exception:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        return obj
    return None


def _has_attr(dotted: str) -> bool:
    """True if ``a.b.NAME`` names an attribute that exists (None-valued or annotated-only
    class attributes included)."""
    head, _, last = dotted.rpartition(".")
    holder = _import(head) if head else None
    if holder is None:
        return False
    return hasattr(holder, last) or last in getattr(holder, "__annotations__", {})


def _canonical(obj) -> str | None:
    if inspect.ismodule(obj):
        return obj.__name__
    mod = getattr(obj, "__module__", None)
    qual = getattr(obj, "__qualname__", None)
    if mod and qual:
        return f"{mod}.{qual}"
    return None


def _candidates(target: str, modname: str | None, classname: str | None):
    target = target.lstrip(".~")
    yield target
    obj = _import(target)
    if obj is not None:
        yield _canonical(obj)
    if modname:
        # a name the referring module imports or defines (``SceneError`` in a module that
        # imports it), or a method of the referring class
        if classname:
            yield f"{modname}.{classname}.{target}"
        head, _, rest = target.partition(".")
        mod = _import(modname)
        if mod is not None and hasattr(mod, head):
            obj = getattr(mod, head)
            for attr in rest.split(".") if rest else []:
                obj = getattr(obj, attr, None)
            if obj is not None:
                yield _canonical(obj)
                if not rest and getattr(obj, "__module__", None):
                    yield f"{obj.__module__}.{head}"   # module-level data
        # a module's relatives (``.base`` in lammpsgran.analysis.frames)
        pkg = modname
        while pkg:
            yield f"{pkg}.{target}"
            pkg = pkg.rpartition(".")[0]


_RELATIVE = re.compile(r":(?P<role>(?:py:)?(?:mod|func|class|meth|attr|data|exc|obj)):"
                       r"`(?P<tilde>~?)(?P<target>\.[A-Za-z_][\w.]*)`")
_BARE = re.compile(r":(?P<role>(?:py:)?(?:func|class|meth|attr|data|exc|obj)):"
                   r"`(?P<tilde>~?)(?P<target>[A-Za-z_]\w*)`")


def absolute_refs(app, what, name, obj, options, lines):
    """``:mod:`.base``` in a docstring means the module's relative: spelt out here, because
    autosummary's one-line summaries are rendered in the parent module's page, where the
    relative name would be ambiguous (``.base`` is four modules)."""
    mod = name if what == "module" else getattr(obj, "__module__", None) or name.rpartition(".")[0]
    if not mod:
        return

    def spell(m):
        target = m.group("target")
        base = mod
        while base:
            full = base + target
            if _import(full) is not None:
                shown = full.rsplit(".", 1)[-1] if m.group("tilde") else target.lstrip(".")
                return f":{m.group('role')}:`{shown} <{full}>`"
            base = base.rpartition(".")[0]
        return m.group(0)

    module = _import(mod)

    def spell_bare(m):
        # a bare name the object's class or module defines or imports (``:data:`KN```,
        # ``:attr:`parameters``` in a class), spelt out for the same reason
        target = m.group("target")
        if what == "class" and hasattr(obj, target):
            full = f"{obj.__module__}.{obj.__qualname__}.{target}"
        elif module is not None and hasattr(module, target):
            full = f"{mod}.{target}"
        else:
            return m.group(0)
        return f":{m.group('role')}:`{target} <{full}>`"

    lines[:] = [_RELATIVE.sub(spell, line) for line in lines]
    # the summary autosummary shows (the first paragraph): bare names too; only there, as
    # the longer spelling would break a simple table's columns further down
    end = next((i for i, line in enumerate(lines) if not line.strip()), len(lines))
    lines[:end] = [_BARE.sub(spell_bare, line) for line in lines[:end]]
    lines[:] = _abs_values("\n".join(lines)).split("\n")


_LITERAL = re.compile(r"(``.*?``)", re.S)
_ABS = re.compile(r"(?<![|`\w])\|([^|`\n]*[^|`\s])\|(?![|`\w^])")


def _abs_values(line: str) -> str:
    """``|x_i - x_j|`` in the docstrings is an absolute value, not a reST substitution:
    outside inline literals it becomes a literal."""
    if "|" not in line:
        return line
    parts = _LITERAL.split(line)
    return "".join(p if p.startswith("``") else _ABS.sub(r"``|\1|``", p) for p in parts)


def _prose_type(target: str) -> bool:
    """A type written as prose (``(N, 2) array [m]``, ``'dict[str, float]'``): no Python
    name, so nothing to link and nothing broken."""
    return bool(re.search(r"[\s\[\]()'\"/,|-]", target)) or target[:1].isdigit()


def _documented_parent(objects, dotted):
    """The nearest documented object holding ``dotted`` (an undocumented constant or private
    helper links to its module, a class attribute to its class)."""
    parts = dotted.split(".")
    for i in range(len(parts) - 1, 0, -1):
        head = ".".join(parts[:i])
        if head in objects:
            return head
    return None


def resolve(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    if node.get("reftype") in ("class", "obj") and _prose_type(node["reftarget"]):
        return contnode
    domain = env.get_domain("py")
    target = node["reftarget"]
    modname, classname = node.get("py:module"), node.get("py:class")
    objects = domain.objects
    for cand in _candidates(target, modname, classname):
        if cand and cand in objects:
            return _ref(app, env, node, contnode, cand)
    # an existing but undocumented name (module data, a private helper): its holder
    for cand in _candidates(target, modname, classname):
        if cand and _import(cand) is not None or (cand and _has_attr(cand)):
            parent = _documented_parent(objects, cand)
            if parent:
                return _ref(app, env, node, contnode, parent)
    # the unique documented object of that name (suffix match)
    short = target.lstrip(".~")
    hits = [name for name in objects if name == short or name.endswith("." + short)]
    if len(hits) == 1:
        return _ref(app, env, node, contnode, hits[0])
    if len(hits) > 1 and modname:
        # the nearest: the one sharing the longest package prefix with the referring module
        def shared(name):
            a, b = name.split("."), modname.split(".")
            n = 0
            while n < min(len(a), len(b)) and a[n] == b[n]:
                n += 1
            return n
        best = max(shared(h) for h in hits)
        near = [h for h in hits if shared(h) == best]
        if len(near) == 1:
            return _ref(app, env, node, contnode, near[0])
    return None


def _ref(app, env, node, contnode, fullname):
    from sphinx.util.nodes import make_refnode
    entry = env.get_domain("py").objects[fullname]
    return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id, contnode,
                        fullname)


def _napoleon_inline_types_off():
    """Napoleon reads the first line of an attribute's or property's docstring as
    ``type: description``; this project's say ``The laws that act: ...``, prose with a colon,
    so that reading is switched off (types come from the annotations)."""
    from sphinx.ext.napoleon import docstring

    def consume_inline_attribute(self):
        return "", list(self._consume_to_end())

    docstring.GoogleDocstring._consume_inline_attribute = consume_inline_attribute


def setup(app):
    _napoleon_inline_types_off()
    app.connect("builder-inited", lambda app: generate.write_all(app.srcdir))
    app.connect("missing-reference", resolve)
    app.connect("autodoc-process-docstring", absolute_refs)
    return {"parallel_read_safe": True, "parallel_write_safe": True}

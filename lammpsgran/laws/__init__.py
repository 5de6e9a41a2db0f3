"""Contact laws, one file each: parameters (declared once, :mod:`.params`), capabilities, the
physics of one binary collision, the frequency and damping of the stability bound and the
NumPy force.

Adding a law means adding one file with a :class:`~lammpsgran.laws.base.ContactLaw`
subclass decorated with :func:`~lammpsgran.laws.base.register`, and importing it below (the
registry line).  ``make_law(model, **params)`` builds a law by name; :func:`models` lists the
names (registration order: the order error messages list them in).
"""

from __future__ import annotations

from lammpsgran.laws.base import (LISTENERS, REGISTRY, ContactLaw, Pair,  # noqa: F401
                                  SpringDashpot, as_pair, register)
from lammpsgran.laws.params import Param  # noqa: F401
# the registry: registration order is the order error messages list the models in
from lammpsgran.laws import lennard_jones, hooke, ciamarra, cundall_strack  # noqa: F401,E402
from lammpsgran.laws import hertz_mindlin  # noqa: F401,E402


#: the entry-point group a package names its own laws in (``[project.entry-points.
#: "lammpsgran.laws"]`` ``name = "module"``): each module is imported once, after the laws
#: above, and registers its laws (and, if LAMMPS is to run them, their renderings)
ENTRY_POINTS = "lammpsgran.laws"


def _load_entry_points() -> None:
    from importlib.metadata import entry_points
    for ep in entry_points(group=ENTRY_POINTS):
        try:
            ep.load()
        except Exception as exc:   # noqa: BLE001 - a broken plug-in must not break lammpsgran
            import warnings
            warnings.warn(f"lammpsgran: the law module {ep.value!r} (entry point {ep.name!r}) "
                          f"could not be loaded: {type(exc).__name__}: {exc}", stacklevel=2)


def models() -> tuple[str, ...]:
    """The registered ``contact.model`` names (a law registered later is one too)."""
    return tuple(REGISTRY)


def law_class(model: str) -> type[ContactLaw]:
    try:
        return REGISTRY[model]
    except (KeyError, TypeError):
        from lammpsgran.errors import SceneError
        raise SceneError("contact.model", model, "must be one of "
                         + ", ".join(repr(m) for m in REGISTRY)) from None


def make_law(model: str, **params) -> ContactLaw:
    """The law named ``model`` with ``params`` (its declared parameters; others are an
    error naming the ones it takes)."""
    params.pop("model", None)
    cls = law_class(model)
    unknown = sorted(set(params) - set(cls.recorded()))
    if unknown:
        from lammpsgran.errors import SceneError
        raise SceneError(f"contact.{unknown[0]}", params[unknown[0]],
                         f"not a parameter of {model!r} (it takes "
                         f"{', '.join(cls.recorded()) or 'none'})")
    return cls(**params)


def law_of(record: dict | None) -> ContactLaw | None:
    """The law a run's manifest records (``Manifest.law``, :meth:`ContactLaw.to_dict`), or
    None for a record without a known model: so a report asks the law, not its name.  Keys
    the law does not take (the flat record of every law's parameters that manifests held
    before 0.2.0) are ignored."""
    record = dict(record or {})
    model = record.pop("model", None)
    if model not in REGISTRY:
        return None
    cls = REGISTRY[model]
    return cls(**{k: v for k, v in record.items() if k in cls.recorded()})


_load_entry_points()

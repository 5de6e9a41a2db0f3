"""Contact laws, one file each: parameters, the physics of one binary collision, the
frequency and damping of the stability bound, the LAMMPS lines and the NumPy force.

Adding a fifth law means adding one file with a :class:`~lammpsgran.laws.base.ContactLaw`
subclass decorated with :func:`~lammpsgran.laws.base.register`, importing it below, and its
tests. ``make_law(model, **params)`` builds a law by name; ``MODELS`` lists the names.
"""

from __future__ import annotations

from lammpsgran.laws.base import REGISTRY, ContactLaw, GranularLaw, register  # noqa: F401
# registration order is the order error messages list the models in
from lammpsgran.laws import lennard_jones, hooke, ciamarra, cundall_strack  # noqa: F401,E402
from lammpsgran.laws.ciamarra import (SEED_GAMMA_N, SEED_GAMMA_S, SEED_KN,  # noqa: F401,E402
                                      SEED_MU)

MODELS = tuple(REGISTRY)
GRANULAR_MODELS = tuple(name for name, cls in REGISTRY.items() if cls.granular)


def law_class(model: str) -> type[ContactLaw]:
    try:
        return REGISTRY[model]
    except KeyError:
        raise ValueError(f"contact.model = {model!r}: must be one of "
                         + ", ".join(repr(m) for m in MODELS)) from None


def make_law(model: str, **params) -> ContactLaw:
    """The law named ``model`` with ``params`` (the fields of :class:`ContactLaw`)."""
    params.pop("model", None)
    return law_class(model)(**params)

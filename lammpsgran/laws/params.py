"""A contact law's parameters, declared once: :class:`Param` (name, converter, unit, default,
what a given 0 means, help, and the table of the scene file it is read from), and the
declarations the laws share (:data:`KN`, :data:`GAMMA_N`, :data:`MU`, ...).

A law lists the parameters it takes in its ``parameters`` tuple (as HOOMD-blue's operations
declare their type parameters); everything else is derived from that tuple: the law's
dataclass fields (:func:`lammpsgran.laws.base.register`), the scene's ``[contact]`` and
``[contact.material]`` keys, their checks, error messages, defaults, README rows and
``scene.toml`` lines (:mod:`lammpsgran.scene.schema.table`), the keys ``[walls.contact]``
allows, and what the manifest records.  A parameter several laws take is one object here, so
the scene has one ``contact.kn`` whatever law reads it; a law with a parameter no other law has
declares it in its own file.

Every range is finite and physical (it bounds what the engines derive from it: a stiffness of
1e300 N/m would overflow a step's arithmetic) and says why it is where it is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from lammpsgran.converters import (Converter, Derived, Table, in_range, nonnegative_real,
                                   positive_real)

# ranges (SI)
MIN_STIFFNESS, MAX_STIFFNESS = 1e-3, 1e12   # N/m: kn, kt
MAX_DAMPING = 1e9                       # 1/s: gamma_n, gamma_t
MAX_FRICTION = 10.0                     # mu
MIN_EPSILON, MAX_EPSILON = 1e-20, 1e6   # J: LJ well depth
MAX_CUTOFF_SIGMA = 10.0                 # LJ cutoff / sigma: beyond it every pair is a neighbour
MIN_YOUNG, MAX_YOUNG = 1e3, 1e13        # Pa: soft gels .. diamond
MIN_LENGTH, MAX_LENGTH = 1e-6, 1e2      # m: LJ sigma and cutoff (the disks' own range)

# Seed report section 2.2.2 (Ciamarra, Coniglio & Nicodemi, PRL 92, 194301 (2004)).
SEED_KN = 3.2e3        # kg/s^2 = N/m
SEED_GAMMA_N = 1.0e4   # 1/s
SEED_GAMMA_S = 8.0e3   # 1/s
SEED_MU = 0.28

_SAME = object()


@dataclass(frozen=True)
class Param:
    """One parameter of a contact law.

    ``name``: the key (``contact.<name>``, or ``contact.material.<name>`` when ``table`` is
    ``"material"``) and the law's attribute.  ``check``: its converter (type and allowed
    range).  ``default``: the value when the key is absent, or a :class:`Derived` computed
    from the scene (``sigma``: the mean diameter), or :data:`REQUIRED` (no default: a law
    that needs it says so).  ``unit``: SI unit ("" if none).  ``help``: what it means, one
    line.  ``zero``: what a given 0 means (``kt = 0`` is 2/7 kn, LAMMPS's NULL).
    ``record``: whether the law keeps it as an attribute (and the manifest records it);
    False for an input that the plan turns into other parameters (``material`` for the
    Hooke family: kn, kt and gamma_n from the 2D line contact).  ``superseded``: the key of an
    input that, when given, sets this parameter instead (``"material"`` for ``kn``).
    ``placeholder``: the attribute's value where the default is derived.
    ``wall``: whether ``[walls.contact]`` may override it for free-disk/wall-disk pairs.
    ``fields``: for a sub-table parameter (``material``), the parameters of its keys.
    """

    name: str
    check: Converter
    default: Any
    unit: str = ""
    help: str = ""
    zero: Derived | None = None
    table: str = ""
    record: bool = True
    superseded: str = ""
    placeholder: Any = _SAME
    wall: bool = True
    fields: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "check", self.check.with_unit(self.unit))
        if self.placeholder is _SAME:
            object.__setattr__(self, "placeholder", 0.0 if isinstance(
                self.default, Derived) or self.default is REQUIRED else self.default)

    @property
    def key(self) -> str:
        """The dotted scene key: ``contact.kn``, ``contact.material.youngs_modulus``."""
        return ".".join(p for p in ("contact", self.table, self.name) if p)

    @property
    def pytype(self):
        return self.check.pytype


class _Required:
    def __repr__(self):
        return "REQUIRED"


#: a parameter without a default: the scene must give it
REQUIRED = _Required()


def _mean_diameter(s):
    return s.mean_diameter


# --------------------------------------------------------------- the Hooke family's
KN = Param("kn", positive_real(MAX_STIFFNESS, floor=MIN_STIFFNESS), SEED_KN, "N/m",
           "normal stiffness (seed: 3.2e3)", superseded="material")
KT = Param("kt", nonnegative_real(MAX_STIFFNESS), 0.0, "N/m",
           "tangential stiffness of the slip-history spring",
           zero=Derived(lambda s: 2.0 / 7.0 * s.contact.kn, "2/7 kn, LAMMPS's NULL"),
           superseded="material")
GAMMA_N = Param("gamma_n", nonnegative_real(MAX_DAMPING), SEED_GAMMA_N, "1/s",
                "normal damping rate, force = m_eff gamma_n v_n (seed: 1e4)",
                superseded="material")
GAMMA_T = Param("gamma_t", nonnegative_real(MAX_DAMPING), SEED_GAMMA_S, "1/s",
                "tangential damping rate, the seed's gamma_s (seed: 8e3)")
MU = Param("mu", nonnegative_real(MAX_FRICTION), SEED_MU, "",
           "Coulomb friction coefficient (seed: 0.28)")

# --------------------------------------------------------------- material constants
YOUNGS_MODULUS = Param("youngs_modulus", positive_real(MAX_YOUNG, floor=MIN_YOUNG), REQUIRED,
                       "Pa", "Young's modulus", table="material")
POISSON_RATIO = Param("poisson_ratio", in_range(-1, 0.5, lo_open=True), REQUIRED, "",
                      "Poisson's ratio (plane stress allows 1/2)", table="material")
RESTITUTION = Param("restitution", in_range(0, 1, lo_open=True), REQUIRED, "",
                    "coefficient of restitution of a head-on collision", table="material")
#: ``[contact.material]`` as an input of the Hooke family: kn, kt and gamma_n from the 2D Hertz
#: line contact (lammpsgran/elastic/forcelaw.py)
MATERIAL = Param("material", Table(section="contact.material", optional=True), {}, "", "`{youngs_modulus, poisson_ratio, "
                 "restitution}`: sets kn, kt and gamma_n from the 2D line contact (given "
                 "values of those are superseded)", record=False, wall=False,
                 fields=(YOUNGS_MODULUS, POISSON_RATIO, RESTITUTION))

# --------------------------------------------------------------- Lennard-Jones
EPSILON = Param("epsilon", positive_real(MAX_EPSILON, floor=MIN_EPSILON), 1e-4, "J",
                "LJ well depth", wall=False)
SIGMA = Param("sigma", positive_real(MAX_LENGTH, floor=MIN_LENGTH),
              Derived(_mean_diameter, "the mean particle diameter"), "m", "LJ length",
              wall=False)
CUTOFF = Param("cutoff", positive_real(MAX_CUTOFF_SIGMA * MAX_LENGTH, floor=MIN_LENGTH),
               Derived(lambda s: 2.5 * s.contact.sigma, "2.5 sigma"), "m",
               "LJ cutoff (unshifted potential)", wall=False)

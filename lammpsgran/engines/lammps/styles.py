"""How LAMMPS runs each contact law: its pair style and coefficients, the lammpsgran plugin
style it needs and what LAMMPS runs where that cannot be built, the setup of a resumed run,
the flat walls of a measurement variant, and the deck's choices.  The one home of the LAMMPS
side of a law (the laws themselves hold physics only, :mod:`lammpsgran.laws`).

A rendering is a :class:`Style` registered for a law class with :func:`renders`;
:func:`style_of` finds it (a law LAMMPS has no rendering for runs on ``--engine numpy``
only, and says so before anything runs).  What it produces is a :class:`PairLines`:

* ``pair_style`` arguments and the ``pair_coeff`` lines, ``* *`` for the grains and, with
  ``[walls.contact]`` (a ``wall_law``), one line for the pairs of the free types with the
  wall and wheel types (``1*F G*N``: types are numbered free first,
  :func:`lammpsgran.setup.system.atom_types`);
* ``plugin``: the pair style of lammpsgran's own library the lines need ("" for stock
  LAMMPS), and a fallback (:meth:`Style.fallback`) used when it cannot be built;
* ``resume_setup``: for a law with a slip history, the pair commands a resumed run's setup
  evaluates its forces with (no tangential force, so that the setup's Coulomb rescale cannot
  rewrite the history the restart restored: :mod:`.checkpoint`).

Per law (checked against the wheel's LAMMPS, 22 Jul 2025; ``pair granular``'s conventions
were read in its sources and reproduced bit for bit, ``lammpsgran/laws/hertz_mindlin.py``):

=================  ===============================  ===============================================
law                without ``[walls.contact]``      with it (per-type-pair coefficients)
=================  ===============================  ===============================================
hooke              ``gran/hooke``                   ``gran/hooke/typed`` (lammpsgran's:
                                                    gran/hooke's doubles; fallback
                                                    ``granular``, torques about the contact
                                                    point)
cundall-strack     ``gran/hooke/history``           ``granular hooke ... linear_history``
                   (``gran/hooke`` at mu = 0)       for every pair (both engines follow its
                                                    conventions, see :class:`CundallStrackStyle`)
ciamarra           ``gran/ciamarra`` (plugin;       ``gran/ciamarra`` with ``pair_coeff I J
                   fallback: the gran/hooke         kn gamma_n gamma_t mu``
                   mapping)
hertz-mindlin      ``granular hertz/material ...    a second ``pair_coeff``
                   coeff_restitution ...
                   mindlin``
lennard-jones      ``lj/cut``                       (walls take the law's own contact)
=================  ===============================  ===============================================
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING

from lammpsgran.laws import ContactLaw, Pair
from lammpsgran.laws.ciamarra import Ciamarra
from lammpsgran.laws.collision import hooke_collision, hooke_gamma_for_restitution
from lammpsgran.laws.cundall_strack import CundallStrack, CundallStrackGranular
from lammpsgran.laws.hertz_mindlin import HertzMindlin
from lammpsgran.laws.hooke import Hooke
from lammpsgran.laws.lennard_jones import LennardJones

if TYPE_CHECKING:
    from lammpsgran.engines.lammps.plugins import PluginStatus


def _f(x: float) -> str:
    """Shortest text that parses back to the same double (decks are read back exactly)."""
    return repr(float(x))


@dataclass
class PairLines:
    """The pair part of a deck (see the module docstring)."""

    style: str
    coeffs: list[str]
    comment: str = ""
    plugin: str = ""
    resume_setup: list[str] = field(default_factory=list)


@dataclass
class Types:
    """The atom types a deck's per-type-pair lines address: ``free`` (``"1*3"``), ``ghost``
    (wall and wheel types, ``"4*5"``), either "" when there is none."""

    free: str = ""
    ghost: str = ""

    @classmethod
    def of(cls, table: list[dict]) -> "Types":
        """The spans of a type table (``table`` of :func:`lammpsgran.setup.system.atom_types`,
        one ``{"type", "role", ...}`` per type): ``"lo*hi"`` (or ``"k"`` for one type) of the
        free types and of the others (wall and wheel), "" where there is none.  Types are
        numbered free first, so each span holds its role's types only."""
        def span(ts):
            if not ts:
                return ""
            return f"{min(ts)}*{max(ts)}" if len(ts) > 1 else str(ts[0])
        return cls(span([t["type"] for t in table if t["role"] == "free"]),
                   span([t["type"] for t in table if t["role"] != "free"]))

    def walls(self) -> str:
        """``"I J"`` of the free/ghost pairs, or "" (no free or no ghost disks)."""
        return f"{self.free} {self.ghost}" if self.free and self.ghost else ""


class Style:
    """How LAMMPS runs one law class."""

    def lines(self, law, wall_law, types: Types) -> PairLines:
        """The pair part of the deck that runs ``law`` on every pair and, when ``wall_law``
        is given (``[walls.contact]``; None: the grains' law everywhere), ``wall_law`` on the
        pairs of free and ghost disks (``types.walls()``), as :class:`PairLines`: its
        ``plugin`` names the lammpsgran pair style the lines need ("" for stock LAMMPS;
        :meth:`fallback` says what runs when that cannot be built).  Each rendering
        overrides it."""
        raise NotImplementedError

    def wall_fix(self, law) -> str:
        """``fix wall/gran`` arguments for flat walls of ``law`` (the box's measurement
        variant): LAMMPS knows the stock styles only."""
        raise ValueError(f"{law.name}: LAMMPS has no flat wall of this law")

    def choices(self, law, wall_law) -> list[dict]:
        """Cheaper forms the deck uses where the physics is the same, and why."""
        return []

    def fallback(self, law, wall_law, types: Types, reference: Pair | None, reason: str
                 ) -> tuple[PairLines, ContactLaw, ContactLaw | None, str]:
        """What LAMMPS runs when the plugin style of :meth:`lines` cannot be built
        (``reason``) for a scene whose typical pair is ``reference``: the lines, the laws it
        integrates then (the grains', the walls'), and the warning that says what that
        costs."""
        raise NotImplementedError

    def notes(self, law, reference: Pair) -> dict:
        """What the manifest should record about how LAMMPS can run ``law`` for a scene whose
        typical pair is ``reference`` (ciamarra: the mapping its fallback would run), as
        JSON-ready records."""
        return {}


STYLES: dict[type, Style] = {}


def renders(law_class: type):
    """Class decorator: register a :class:`Style` as how LAMMPS runs ``law_class``."""
    def deco(cls):
        STYLES[law_class] = cls()
        return cls
    return deco


def style_of(law: ContactLaw | type) -> Style:
    """The rendering of ``law``'s class (or of the law class ``law``); an input error naming
    the laws LAMMPS runs when it has none (the law then runs on the NumPy engine only)."""
    try:
        return STYLES[law if isinstance(law, type) else type(law)]
    except KeyError:
        from lammpsgran.errors import SceneError
        known = ", ".join(repr(c.name) for c in STYLES)
        raise SceneError("contact.model", law.name,
                         f"LAMMPS has no rendering of this law (it runs {known}); run it with "
                         "--engine numpy, or register one "
                         "(lammpsgran.engines.lammps.styles.renders)") from None


def runs_in_lammps(law: ContactLaw | type) -> bool:
    """Whether LAMMPS has a rendering of ``law``'s class (or of the law class ``law``),
    registered with :func:`renders`; False: the law runs on ``--engine numpy`` only
    (:func:`style_of` would raise)."""
    return (law if isinstance(law, type) else type(law)) in STYLES


def _walls_comment(wall_law) -> str:
    return ("" if wall_law is None else
            f"\n# Free-disk/wall-disk pairs ([walls.contact]): {wall_law.summary()}.")


# --------------------------------------------------------------------- the Hooke family
def _viscous(law) -> str:
    """``kn gamma_n gamma_t mu`` of a viscous-Coulomb law, shortest doubles."""
    return f"{_f(law.kn)} {_f(law.gamma_n)} {_f(law.gamma_t)} {_f(law.mu)}"


def _granular_hooke(law, tangential: str) -> str:
    """``pair granular`` coefficients of a spring-dashpot law: the spring ``kn``, the dashpot
    ``mass_velocity`` (``eta_n = gamma_n m_eff``, as gran/hooke's), the tangential
    ``linear_nohistory x_gamma_t mu`` or ``linear_history kt x_gamma_t mu`` with ``x_gamma_t =
    gamma_t / gamma_n`` (its dashpot is ``x_gamma_t eta_n``: ``m_eff gamma_t``)."""
    x = law.gamma_t / law.gamma_n if law.gamma_n else 0.0
    tang = (f"linear_nohistory {_f(x)} {_f(law.mu)}" if tangential == "nohistory" else
            f"linear_history {_f(law.kt)} {_f(x)} {_f(law.mu)}")
    return (f"hooke {_f(law.kn)} {_f(law.gamma_n)} damping mass_velocity tangential {tang} "
            "rolling none twisting none")


def _granular_lines(law, wall_law, types: Types, tangential: str, comment: str
                    ) -> PairLines:
    coeffs = [f"* * {_granular_hooke(law, tangential)}"]
    if wall_law is not None and types.walls():
        coeffs.append(f"{types.walls()} {_granular_hooke(wall_law, tangential)}")
    setup = []
    if tangential == "history":
        # kt = gamma_t = 0 in a resumed run's setup: no tangential force, so its Coulomb
        # rescale cannot rewrite the history the restart restored
        setup = [f"pair_coeff * * {_granular_hooke(law.replace(kt=0.0, gamma_t=0.0), tangential)}"]
        if wall_law is not None and types.walls():
            setup.append(f"pair_coeff {types.walls()} "
                         f"{_granular_hooke(wall_law.replace(kt=0.0, gamma_t=0.0), tangential)}")
    return PairLines("granular", coeffs, comment + _walls_comment(wall_law),
                     resume_setup=setup)


_LEVER = ("torques about the middle of the overlap (lever r - delta/2, pair granular's) "
          "instead of the full radius")


@renders(Hooke)
class HookeStyle(Style):
    """``gran/hooke``; with a wall law ``gran/hooke/typed`` (lammpsgran's plugin: the same
    law, the same doubles, per-type-pair coefficients)."""

    def lines(self, law, wall_law, types):
        """Without a wall law stock ``pair_style gran/hooke kn NULL gamma_n gamma_t mu 1``
        (no history, no plugin); with one ``gran/hooke/typed kn gamma_n gamma_t mu`` (the
        plugin) and a second ``pair_coeff`` with the wall law's coefficients for the free/ghost
        pairs, when the scene has both."""
        if wall_law is None:
            return PairLines(f"gran/hooke {_f(law.kn)} NULL {_f(law.gamma_n)} "
                             f"{_f(law.gamma_t)} {_f(law.mu)} 1", ["* *"],
                             "# Hooke spring-dashpot normal force; viscous tangential force "
                             "capped at mu |F_n|;\n# no history is kept (gran/hooke).")
        return PairLines(f"gran/hooke/typed {_viscous(law)}",
                         ["* *"] + ([f"{types.walls()} {_viscous(wall_law)}"]
                                    if types.walls() else []),
                         "# Hooke spring-dashpot normal force; viscous tangential force "
                         "capped at mu |F_n|;\n# gran/hooke/typed is gran/hooke with "
                         "per-type-pair coefficients (lammpsgran's plugin)."
                         + _walls_comment(wall_law), plugin="gran/hooke/typed")

    def wall_fix(self, law):
        return f"hooke {_f(law.kn)} NULL {_f(law.gamma_n)} {_f(law.gamma_t)} {_f(law.mu)} 1"

    def fallback(self, law, wall_law, types, reference, reason):
        lines = _granular_lines(law, wall_law, types, "nohistory",
                                "# FALLBACK: gran/hooke/typed could not be built ("
                                + _short(reason) + "),\n# so pair granular runs the same "
                                "forces with " + _LEVER + ".")
        return lines, law, wall_law, (f"the gran/hooke/typed plugin is unavailable ({_first(reason)}):"
                             " LAMMPS runs pair granular, the same forces but " + _LEVER +
                             " (a difference of ~1e-9 m over a collision); install a C++ "
                             "compiler and run `lammpsgran plugin build`")

    def choices(self, law, wall_law):
        return _rotation_choice(law, wall_law)


def _rotation_choice(law, wall_law) -> list[dict]:
    laws = [law] + ([wall_law] if wall_law is not None else [])
    if any(lw.rotates for lw in laws):
        return []
    return [{"choice": "fix nve instead of fix nve/sphere disc", "key": "rotation",
             "reason": f"{law.no_torque_reason()}: no torque, so spins stay constant"}]


def _short(reason: str) -> str:
    return " ".join(str(reason or "not tried").split())[:200]


def _first(reason: str) -> str:
    return (str(reason or "not built").splitlines() or ["not built"])[0]


@renders(CundallStrack)
class CundallStrackStyle(Style):
    """``gran/hooke/history`` (``gran/hooke`` at ``mu = 0``: no tangential force, no
    history).  With a wall law every pair runs as ``pair granular hooke ... linear_history``
    (the per-type-pair style; the stock history style takes one set of coefficients), and
    the NumPy engine follows that style's conventions for the run
    (:meth:`lammpsgran.laws.cundall_strack.CundallStrack.with_walls`): torques about the
    middle of the overlap, and a history turned into the tangent plane with its length kept
    (gran/hooke/history projects it); 3.6e-8 m apart over a 200-step oblique collision."""

    def lines(self, law, wall_law, types):
        """With a wall law (or for
        :class:`~lammpsgran.laws.cundall_strack.CundallStrackGranular`) ``pair granular hooke
        ... linear_history`` for every pair, a second ``pair_coeff`` for the free/ghost pairs;
        at ``mu = 0`` (no history) stock ``gran/hooke``; else ``gran/hooke/history kn kt gamma_n
        gamma_t mu 1``.  ``resume_setup`` (the two history styles): the same pair commands with
        ``kt = gamma_t = 0``, for a resumed run's setup (no tangential force)."""
        if wall_law is not None or isinstance(law, CundallStrackGranular):
            return _granular_lines(law, wall_law, types, "history",
                                   "# Cundall-Strack as pair granular computes it (every pair: "
                                   "the per-type-pair style):\n# spring-dashpot normal force, "
                                   "tangential spring on the slip history plus a dashpot,\n# "
                                   "capped at mu |F_n|; " + _LEVER + ".")
        if not law.history:
            return PairLines(f"gran/hooke {_f(law.kn)} NULL {_f(law.gamma_n)} "
                             f"{_f(law.gamma_t)} 0.0 1", ["* *"],
                             "# Cundall-Strack with mu = 0: the Coulomb cap is zero, so the "
                             "tangential force\n# vanishes with or without history; gran/hooke "
                             "is the same physics, cheaper.")
        return PairLines(f"gran/hooke/history {_f(law.kn)} {_f(law.kt)} {_f(law.gamma_n)} "
                         f"{_f(law.gamma_t)} {_f(law.mu)} 1", ["* *"],
                         "# Cundall-Strack: spring-dashpot normal force, tangential spring on "
                         "the slip\n# history plus a dashpot, capped at mu |F_n| "
                         "(gran/hooke/history).",
                         # kt = gamma_t = 0: no tangential force in the setup of a resumed
                         # run, so its Coulomb rescale cannot rewrite the restored history
                         resume_setup=[f"pair_style gran/hooke/history {_f(law.kn)} 0.0 "
                                       f"{_f(law.gamma_n)} 0.0 {_f(law.mu)} 1"])

    def wall_fix(self, law):
        if not law.history:
            return f"hooke {_f(law.kn)} NULL {_f(law.gamma_n)} {_f(law.gamma_t)} 0.0 1"
        return (f"hooke/history {_f(law.kn)} {_f(law.kt)} {_f(law.gamma_n)} {_f(law.gamma_t)} "
                f"{_f(law.mu)} 1")

    def choices(self, law, wall_law):
        out = []
        if wall_law is None and not law.history:
            out.append({"choice": "gran/hooke instead of gran/hooke/history",
                        "key": "history", "reason": "mu = 0: the Coulomb cap is zero, so the "
                        "tangential force vanishes with or without a slip history"})
        return out + _rotation_choice(law, wall_law)


#: cundall-strack with walls of their own runs in pair granular's formulation (the same style)
STYLES[CundallStrackGranular] = STYLES[CundallStrack]


# ----------------------------------------------------------------------------- ciamarra
@dataclass(frozen=True)
class CiamarraMapping:
    """The ``gran/hooke`` law with Ciamarra's restitution for one reference pair: what LAMMPS
    runs where lammpsgran's ``gran/ciamarra`` cannot be built (:func:`ciamarra_to_hooke`).

    ``restitution`` and ``ciamarra_contact_time`` are the exact law's for ``reference_m_eff``,
    ``hooke_gamma_n`` the gran/hooke damping with that restitution, ``hooke_restitution``
    (equal to it) and ``hooke_contact_time`` what that damping gives."""

    reference_m_eff: float
    ciamarra_gamma_n: float
    restitution: float
    ciamarra_contact_time: float
    hooke_gamma_n: float
    hooke_restitution: float
    hooke_contact_time: float

    DERIVATION = (
        "Exact law: damping only while approaching; e = w0*delta_max/v0 from the loading "
        "phase (see lammpsgran.laws.collision.ciamarra_collision). gran/hooke damps both "
        "phases: e = exp(-pi*g/(2*w_d)), so g = 2*w0*L/sqrt(pi^2+L^2), L = -ln(e), "
        "w0 = sqrt(kn/m_eff), for the reference pair m_eff. Other pairs (other masses, "
        "wall contacts with m_eff = m) get a slightly different restitution.")

    @property
    def contact_time_error(self) -> float:
        """How much longer the mapping's contact is than the law's (relative)."""
        return self.hooke_contact_time / self.ciamarra_contact_time - 1.0

    def to_dict(self) -> dict:
        """The manifest's record (``notes["ciamarra_mapping"]``), with its derivation."""
        return {**asdict(self), "derivation": self.DERIVATION}


def ciamarra_to_hooke(kn: float, gamma_n: float, m_eff: float) -> CiamarraMapping:
    """Map the loading-only Ciamarra damping onto ``gran/hooke`` for a reference ``m_eff``:
    the fallback where lammpsgran's ``gran/ciamarra`` cannot be built."""
    from lammpsgran.laws.collision import ciamarra_collision
    e, tc = ciamarra_collision(kn, gamma_n, m_eff)
    g = hooke_gamma_for_restitution(kn, m_eff, e)
    e_h, tc_h = hooke_collision(kn, g, m_eff)
    return CiamarraMapping(m_eff, gamma_n, e, tc, g, e_h, tc_h)


def mapped(law: Ciamarra, reference: Pair | float) -> tuple[Hooke, CiamarraMapping]:
    """The ``gran/hooke`` law LAMMPS runs in place of ``law`` when ``gran/ciamarra`` cannot be
    built, and the mapping (:func:`ciamarra_to_hooke` for the reference pair)."""
    m = reference.m_eff if isinstance(reference, Pair) else float(reference)
    mapping = ciamarra_to_hooke(law.kn, law.gamma_n, m)
    return Hooke(kn=law.kn, gamma_n=mapping.hooke_gamma_n, gamma_t=law.gamma_t,
                 mu=law.mu), mapping


@renders(Ciamarra)
class CiamarraStyle(Style):
    """lammpsgran's ``gran/ciamarra`` (the law exactly; per-type-pair coefficients for a wall
    law), or, where it cannot be built, the ``gran/hooke`` mapping with the same restitution
    for the scene's typical pair (:func:`mapped`: a different contact time, 24% longer for the
    seed constants)."""

    def lines(self, law, wall_law, types):
        """``pair_style gran/ciamarra kn gamma_n gamma_t mu`` (lammpsgran's plugin: the law
        exactly) and, with a wall law, a ``pair_coeff`` with its four coefficients for the
        free/ghost pairs.  Where the plugin cannot be built :meth:`fallback` runs the
        ``gran/hooke`` mapping (:func:`mapped`)."""
        coeffs = ["* *"]
        if wall_law is not None and types.walls():
            coeffs.append(f"{types.walls()} {_viscous(wall_law)}")
        return PairLines(f"gran/ciamarra {_viscous(law)}", coeffs,
                         "# Ciamarra (seed eq. 11-12), exactly: Hooke spring, normal dashpot "
                         "m_eff gamma_n\n# |v_n| only while the disks approach, viscous shear "
                         "m_eff gamma_t |v_t| capped\n# at mu |F_n|; pair_style gran/ciamarra "
                         "kn gamma_n gamma_t mu (the plugin above)." + _walls_comment(wall_law),
                         plugin="gran/ciamarra")

    def notes(self, law, reference):
        return {"ciamarra_mapping": mapped(law, reference)[1].to_dict()}

    def fallback(self, law, wall_law, types, reference, reason):
        hooke, m = mapped(law, reference)
        why = (f"# FALLBACK: the gran/ciamarra plugin could not be built ({_short(reason)}),\n"
               "# so gran/hooke runs with the normal damping that gives the same restitution\n"
               f"# e = {m.restitution:.6g} for m_eff = {m.reference_m_eff:.6g} kg "
               f"(gamma_n {law.gamma_n:g} -> {hooke.gamma_n:.6g} 1/s), but a contact\n"
               f"# time of {m.hooke_contact_time * 1e3:.4g} ms instead of the law's "
               f"{m.ciamarra_contact_time * 1e3:.4g} ms. Shear: viscous, capped by Coulomb.")
        whooke = None
        if wall_law is None:
            lines = HookeStyle().lines(hooke, None, types)
            lines = PairLines(lines.style, lines.coeffs, why)
        else:
            whooke, _ = mapped(wall_law, m.reference_m_eff)
            lines = _granular_lines(hooke, whooke, types, "nohistory", why)
        warning = (f"the gran/ciamarra plugin is unavailable ({_first(reason)}): LAMMPS runs "
                   f"the gran/hooke mapping instead, with the same restitution "
                   f"{m.restitution:.4g} but a contact time "
                   f"{m.hooke_contact_time * 1e3:.4g} ms instead of "
                   f"{m.ciamarra_contact_time * 1e3:.4g} ms ({m.contact_time_error:+.0%}) for "
                   f"m_eff = {m.reference_m_eff:.4g} kg; install a C++ compiler and run "
                   "`lammpsgran plugin build`, or use --engine numpy")
        return lines, hooke, whooke, warning

    def wall_fix(self, law):
        """Always raises ValueError: ``fix wall/gran`` takes the stock styles only, so
        ciamarra has no flat walls in LAMMPS."""
        # fix wall/gran knows the stock styles only: flat walls (a measurement variant) get
        # the mapping for the law's own typical pair whatever the pair style is
        raise ValueError("ciamarra: flat walls (fix wall/gran) take stock styles only")

    def choices(self, law, wall_law):
        return _rotation_choice(law, wall_law)


# ------------------------------------------------------------------------ hertz-mindlin
def _hertz(law) -> str:
    """``pair granular`` coefficients of :class:`~lammpsgran.laws.hertz_mindlin.HertzMindlin`:
    ``hertz/material E e nu damping coeff_restitution tangential mindlin NULL x_gamma_t mu``
    (``NULL``: ``k_t = 8 G*`` from E and nu), no rolling or twisting resistance."""
    tang = (f"mindlin NULL {_f(law.tangential_damping)} {_f(law.mu)}" if law.mu > 0 else
            "linear_nohistory 0.0 0.0")
    return (f"hertz/material {_f(law.youngs_modulus)} {_f(law.restitution)} "
            f"{_f(law.poisson_ratio)} damping coeff_restitution tangential {tang} "
            "rolling none twisting none")


@renders(HertzMindlin)
class HertzMindlinStyle(Style):
    """``pair granular`` (stock, per-type-pair by nature): ``hertz/material`` with
    ``coeff_restitution`` damping (the one of LAMMPS's damping models whose restitution is
    the material's at every impact speed; ``tsuji``'s polynomial gives 0.78 for 0.7) and
    ``mindlin`` with its ``k_t`` from E and nu.  At ``mu = 0`` no tangential force exists and
    no history is kept (``linear_nohistory 0 0``)."""

    def lines(self, law, wall_law, types):
        """``pair_style granular`` with ``pair_coeff * * hertz/material E e nu damping
        coeff_restitution tangential mindlin NULL x_gamma_t mu rolling none twisting none``
        (``linear_nohistory 0.0 0.0`` at ``mu = 0``) and, with a wall law, a second
        ``pair_coeff`` for the free/ghost pairs.  Where a history is kept ``resume_setup``
        holds the ``pair_coeff`` lines with ``mindlin 0.0 0.0 mu`` (a resumed run's setup: no
        tangential force)."""
        coeffs = [f"* * {_hertz(law)}"]
        if wall_law is not None and types.walls():
            coeffs.append(f"{types.walls()} {_hertz(wall_law)}")
        laws = [law] + ([wall_law] if wall_law is not None else [])
        setup = []
        if any(lw.history for lw in laws):
            # k_t = x_gamma_t = 0 in a resumed run's setup: no tangential force, so its
            # Coulomb rescale cannot rewrite the history the restart restored
            setup = [f"pair_coeff * * {_hertz(law).replace(self._tang(law), self._tang0(law))}"]
            if wall_law is not None and types.walls():
                setup.append(f"pair_coeff {types.walls()} "
                             f"{_hertz(wall_law).replace(self._tang(wall_law), self._tang0(wall_law))}")
        return PairLines("granular", coeffs,
                         "# Hertz-Mindlin (pair granular): F_n = 4/3 E* sqrt(R_eff) delta^1.5 "
                         "- eta_n v_n, eta_n for the\n# material's restitution "
                         "(coeff_restitution); Mindlin tangential spring k_t = 8 G* a on the\n"
                         "# slip history plus x_gamma_t eta_n, capped at mu |F_n|; the sphere "
                         "law, on disks." + _walls_comment(wall_law), resume_setup=setup)

    @staticmethod
    def _tang(law) -> str:
        return f"mindlin NULL {_f(law.tangential_damping)} {_f(law.mu)}"

    @staticmethod
    def _tang0(law) -> str:
        return f"mindlin 0.0 0.0 {_f(law.mu)}"

    def wall_fix(self, law):
        return f"granular {_hertz(law)}"

    def choices(self, law, wall_law):
        return _rotation_choice(law, wall_law)


# ------------------------------------------------------------------------ lennard-jones
@renders(LennardJones)
class LennardJonesStyle(Style):
    """``lj/cut`` (seed eq. 8-9), unshifted; ``atom_style atomic`` (no torque can arise)."""

    def lines(self, law, wall_law, types):
        """``pair_style lj/cut cutoff`` and ``pair_coeff * * epsilon sigma``; ``wall_law`` is
        not used (the walls take the law's own interaction)."""
        return PairLines(f"lj/cut {_f(law.cutoff)}", [f"* * {_f(law.epsilon)} {_f(law.sigma)}"],
                         "# Lennard-Jones, seed eq. 8-9: U = 4 eps ((sigma/r)^12 - "
                         "(sigma/r)^6), unshifted, r < cutoff.")


def render(law, wall_law, types: Types, plugin: "PluginStatus | None" = None,
           reference: Pair | None = None
           ) -> tuple[PairLines, tuple[ContactLaw, ContactLaw | None], str]:
    """The pair lines LAMMPS runs for ``law`` (and ``wall_law``), the laws it integrates then
    (the grains', the walls') and the warning when that is a fallback ("" otherwise).
    ``plugin``: the status of the plugin style the lines need
    (:class:`~lammpsgran.engines.lammps.plugins.PluginStatus`; None: not built, so the
    fallback), ``reference`` the scene's typical pair (what a fallback is tuned for)."""
    style = style_of(law)
    lines = style.lines(law, wall_law, types)
    if not lines.plugin or (plugin is not None and plugin.available):
        return lines, (law, wall_law), ""
    fb, runs, wruns, warning = style.fallback(law, wall_law, types, reference,
                                              plugin.reason if plugin is not None else "")
    return fb, (runs, wruns), warning


def plugin_style(law, wall_law, types: Types) -> str:
    """The lammpsgran plugin style the LAMMPS lines of ``law`` need ("" for none)."""
    return style_of(law).lines(law, wall_law, types).plugin


__all__ = ["PairLines", "Style", "STYLES", "Types", "renders", "style_of", "render",
           "runs_in_lammps", "plugin_style", "CiamarraMapping", "ciamarra_to_hooke", "mapped"]

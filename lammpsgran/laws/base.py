"""What every contact law is: its parameters (declared once), its capabilities, the physics
of one binary collision, the frequency and damping its stability bound uses, and the NumPy
force it applies.  Laws hold physics only: how an engine renders a law (LAMMPS's pair styles,
plugins and fallbacks) is the engine's (:mod:`lammpsgran.engines.lammps.styles`).

One subclass per law, one file per subclass (:mod:`.hooke`, :mod:`.ciamarra`,
:mod:`.cundall_strack`, :mod:`.hertz_mindlin`, :mod:`.lennard_jones`), registered by name with
:func:`register`, which makes it a dataclass whose fields are its declared
:attr:`ContactLaw.parameters` (:mod:`.params`).  Nothing outside this package asks a law which
model it is: it asks the law a capability (:attr:`ContactLaw.touching`,
:attr:`ContactLaw.rotates`, :attr:`ContactLaw.history`, :attr:`ContactLaw.speed_dependent`).

Conventions (all SI):

* ``delta = r_i + r_j - |x_i - x_j|`` is the overlap [m]; ``v_n`` the normal approach rate
  ``d(delta)/dt`` [m/s]; ``m_eff = m_i m_j / (m_i + m_j)``, or ``m_i`` when ``j`` is a frozen
  wall disk (LAMMPS's ``fix freeze`` rule, see :mod:`lammpsgran.setup.system`).
* A law's record (:meth:`ContactLaw.to_dict`, the manifest's ``law``) holds its model name and
  its own parameters, nothing else.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass, replace
from typing import Callable, ClassVar

import numpy as np

from lammpsgran.laws.contact import kinematics_owned
from lammpsgran.laws.params import Param

REGISTRY: dict[str, type["ContactLaw"]] = {}
#: called with the law class after each registration (the scene schema rebuilds its
#: ``[contact]`` keys when a law with a new parameter arrives)
LISTENERS: list[Callable[[type], None]] = []


def register(cls: type["ContactLaw"]) -> type["ContactLaw"]:
    """Class decorator: make a law available by its ``name`` (its ``contact.model``).

    The class becomes a dataclass whose fields are ``model`` and the parameters it declares
    in :attr:`ContactLaw.parameters` that it keeps (``record``), in that order, with their
    declared defaults; do not add ``@dataclass`` yourself."""
    if "__dataclass_fields__" in cls.__dict__:
        raise TypeError(f"{cls.__name__}: drop @dataclass; @register makes the law a "
                        "dataclass of its declared parameters")
    if not cls.name:
        raise TypeError(f"{cls.__name__}: a law needs a name (its contact.model)")
    seen: dict[str, Param] = {}
    for p in cls.parameters:
        if not isinstance(p, Param):
            raise TypeError(f"{cls.__name__}.parameters: {p!r} is not a "
                            "lammpsgran.laws.params.Param")
        if p.name in seen:
            raise TypeError(f"{cls.__name__}.parameters: {p.name!r} twice")
        seen[p.name] = p
    ann = dict(cls.__dict__.get("__annotations__", {}))
    for p in cls.parameters:
        if p.record:
            ann[p.name] = p.pytype
            setattr(cls, p.name, dataclasses.field(default=p.placeholder))
    cls.__annotations__ = ann
    dataclass(cls)
    REGISTRY[cls.name] = cls
    for listen in list(LISTENERS):
        listen(cls)
    return cls


@dataclass(frozen=True)
class Pair:
    """One pair of disks as a law sees it: ``m_eff`` [kg], ``r_eff = r_i r_j / (r_i + r_j)``
    [m] (a law whose force depends on the curvature uses it), ``speed``: the approach speed of
    an impact [m/s] (a law whose collision depends on it, :attr:`ContactLaw.speed_dependent`,
    uses it; 0 for the others)."""

    m_eff: float
    r_eff: float = 0.0
    speed: float = 0.0


def as_pair(pair: "Pair | float") -> Pair:
    """A :class:`Pair`, from a Pair or from ``m_eff`` alone (the linear laws need no more)."""
    return pair if isinstance(pair, Pair) else Pair(float(pair))


@dataclass
class ContactLaw:
    """A contact law: its parameters (the dataclass fields :func:`register` makes from
    :attr:`parameters`), its capabilities and its physics, SI units."""

    #: the ``contact.model`` name
    name: ClassVar[str] = ""
    #: the parameters the law takes, declared once (:class:`~lammpsgran.laws.params.Param`)
    parameters: ClassVar[tuple[Param, ...]] = ()
    #: one line for ``lammpsgran check`` and the schema: what the law is, who it is from
    about: ClassVar[str] = ""
    #: a ``[contact]`` table that shows the law at work (the ``tradeoff`` command's and the
    #: docs' example; {}: the declared defaults)
    example: ClassVar[dict] = {}

    # ------------------------------------------------------------------ capabilities
    #: forces act only while two disks overlap (found from their radii; a contact has a
    #: duration and a restitution); False: a central pair potential within a cutoff
    touching: ClassVar[bool] = True
    #: the outcome of a collision depends on the impact speed (a nonlinear law)
    speed_dependent: ClassVar[bool] = False
    #: the force depends on the disks' radii of curvature (``r_eff``), not only on overlaps
    curved: ClassVar[bool] = False
    #: torques act about the middle of the overlap (lever ``r - delta/2``, pair granular's)
    #: rather than about the disk's rim (the full radius, the stock gran styles')
    contact_lever: ClassVar[bool] = False
    #: evaluating a sliding contact for a dump (LAMMPS's ``single()``, ``compute pair/local``)
    #: rewrites its slip history (the Coulomb rescale), as pair granular does it: a run's
    #: trajectory then depends on how often contacts are dumped (the engines agree only if
    #: both do it; measured: 2e-5 N on a 7e-3 N contact force at the next step)
    dump_writes_history: ClassVar[bool] = False

    model: str = ""

    def __post_init__(self):
        self.model = self.name

    @property
    def rotates(self) -> bool:
        """True when contacts can exert torque (tangential forces exist), so the engines
        integrate the disks' spins."""
        return False

    @property
    def history(self) -> bool:
        """True when the engines must carry a tangential slip history per contact."""
        return False

    def no_torque_reason(self) -> str:
        """Why no contact can exert a torque ('' if one can)."""
        return "" if self.rotates else "central forces only"

    def reach(self, radius_max: float) -> float:
        """The interaction range [m] of two disks of radius ``radius_max``: ``2 radius_max``
        for a touching law, the cutoff of a potential."""
        return 2.0 * radius_max

    def energy_scale(self) -> float:
        """An energy [J] per disk that the law's own pair energy reaches (the well depth of a
        potential; 0 for a contact law), for the blow-up guard."""
        return 0.0

    # ------------------------------------------------------------------ records
    @classmethod
    def parameter(cls, name: str) -> Param | None:
        """The declaration of parameter ``name`` (its converter, unit, default, range and
        help: a :class:`~lammpsgran.laws.params.Param`), or None if the law has none."""
        return next((p for p in cls.parameters if p.name == name), None)

    @classmethod
    def example_table(cls) -> dict:
        """The ``[contact]`` table of :attr:`example` (with ``model``)."""
        return {"model": cls.name, **cls.example}

    @classmethod
    def recorded(cls) -> tuple[str, ...]:
        """The names of the parameters the law keeps (its record besides ``model``)."""
        return tuple(p.name for p in cls.parameters if p.record)

    def to_dict(self) -> dict:
        """Every parameter by name (SI units), as the manifest records the law."""
        return asdict(self)

    def replace(self, **changes) -> "ContactLaw":
        """A copy with some parameters changed (``law.replace(mu=0.5)``); the law is
        frozen."""
        return replace(self, **changes)

    def with_walls(self) -> "ContactLaw":
        """The form of this law that runs when the walls have a contact of their own
        (``[walls.contact]``): the law itself, unless its per-type-pair formulation differs
        (cundall-strack's, :class:`~lammpsgran.laws.cundall_strack.CundallStrackGranular`)."""
        return self

    # ------------------------------------------------------------- setup and physics
    def prepare(self, reference: "Pair | float") -> dict:
        """Fix whatever depends on the scene's typical pair; returns notes for the manifest
        ({} when nothing is needed)."""
        return {}

    def time_unit(self, pair: "Pair | float") -> float:
        """The time a contact lasts [s]: the collision time (a touching law) or the period of
        the small oscillation (a potential)."""
        raise NotImplementedError

    def stability_mode(self, pair: "Pair | float") -> tuple[float, float]:
        """``(w [rad/s], gamma [1/s])`` of the linearised contact ``x'' = -w^2 x - gamma x'``
        whose velocity Verlet bound limits dt (:func:`lammpsgran.timestep.verlet_bound`), for
        ``pair``: the one home of that frequency and damping."""
        raise NotImplementedError

    def summary(self) -> str:
        """One line for decks and reports: the model and its parameters."""
        parts = [f"{p.name} = {getattr(self, p.name):g}{' ' + p.unit if p.unit else ''}"
                 for p in self.parameters if p.record
                 and isinstance(getattr(self, p.name), (int, float))]
        return f"{self.name} " + ", ".join(parts)

    # -------------------------------------------------------------- 1-D head-on model
    def collision_accel(self, pair: "Pair | float"):
        """The law's 1-D head-on collision model, which ``dt = "auto"`` integrates
        (:func:`lammpsgran.timestep.collide`): a function ``accel(x, u)`` of (N,) arrays, the
        overlap ``x`` [m] and its rate ``u = dx/dt`` [m/s], giving ``d^2x/dt^2`` [m/s^2]
        (zero out of contact).

        Derived from the law's own NumPy force (:meth:`pair_force`) on two disks meeting
        head-on without spin, so the model and the engines cannot disagree; a law may
        override it with a closed form, which ``tests/laws`` then checks against this one.
        ``pair.r_eff`` sets the two radii (equal disks of radius ``2 r_eff``; 1 m when 0)."""
        p = as_pair(pair)
        radius = 2.0 * p.r_eff if p.r_eff > 0 else 1.0

        def accel(x, u):
            x = np.asarray(x, dtype=float)
            u = np.asarray(u, dtype=float)
            on = x > 0
            out = np.zeros(np.broadcast(x, u).shape)
            if not on.any():
                return out
            xo, uo = np.broadcast_to(x, out.shape)[on], np.broadcast_to(u, out.shape)[on]
            r = 2.0 * radius - xo          # centre distance; del = x_i - x_j = (r, 0)
            zero = np.zeros_like(r)
            # the overlap grows at -vnnr / r, so v_i - v_j = -u along del
            k = self.contact_kinematics(np.vstack([r, zero]), r * r,
                                        np.full_like(r, 2.0 * radius), np.vstack([-uo, zero]),
                                        zero.copy(), np.full_like(r, p.m_eff),
                                        np.full_like(r, 0.5 * radius))
            history = np.zeros((2, len(r))) if self.history else None
            ccel = self.pair_force(k, history, 0.0, False)[0]
            out[on] = -(ccel * r) / p.m_eff      # repulsive normal force slows the approach
            return out
        return accel

    # ----------------------------------------------------------------- NumPy force
    def contact_kinematics(self, d, rsq, radsum, vr, wsum, meff, r_eff):
        """How the law sees M contacts: a :class:`~lammpsgran.laws.contact.Kinematics` from
        ``d`` (2, M) ``x_i - x_j`` [m], ``rsq`` (M,) [m^2], ``radsum`` (M,) [m], ``vr`` (2, M)
        ``v_i - v_j`` [m/s], ``wsum`` (M,) ``r_i w_i + r_j w_j`` [m/s], ``meff`` (M,) [kg]
        and ``r_eff`` (M,) [m] (None unless the law is :attr:`curved`).  The stock LAMMPS
        styles' order (:func:`~lammpsgran.laws.contact.kinematics_owned`, which overwrites
        ``radsum``, ``vr`` and ``wsum``); a law LAMMPS computes otherwise overrides it."""
        return kinematics_owned(d, rsq, radsum, vr, wsum, meff)

    def pair_torque(self, k, fs1, fs2):
        """``(tor, offset)`` of M contacts whose tangential force on i is ``(fs1, fs2)``, for a
        law with :attr:`contact_lever`: the torque on disk ``i`` (and on ``j``) is ``-(r_i -
        offset) tor``.  The stock styles' lever is the full radius (``offset`` None), which
        the engine computes itself as ``tor = (dx fs2 - dy fs1) / r``."""
        tor = (k.dx * fs2 - k.dy * fs1) * k.rinv
        return tor, None

    def pair_force(self, k, history=None, dt: float = 0.0, update: bool = False):
        """A touching law on M pairs in contact: ``k`` a
        :class:`lammpsgran.laws.contact.Kinematics`; ``history`` ``(shear1, shear2)`` (M,)
        [m] for a law with a slip history.  Returns ``(ccel, fs1, fs2, new_history)``: normal
        force / r [N/m] (force on i is ``del * ccel``), the tangential force on i [N], and the
        history to keep (or None).  ``update``: advance the history (True), only apply its
        Coulomb rescale (``"setup"``, LAMMPS's setup evaluation) or leave it (False, the
        dump-time ``single()``)."""
        raise NotImplementedError

    def elastic_energy(self, overlap, r_eff):
        """The elastic energy [J] stored in (M,) contacts of ``overlap`` [m] and ``r_eff``
        [m] (the integral of the elastic normal force over the overlap)."""
        raise NotImplementedError

    def elastic_ccel(self, overlap, rinv, r_eff):
        """The velocity-independent part of ``ccel`` [N/m] (the elastic normal force / r) for
        (M,) ``overlap`` [m], ``1/r`` [1/m] and ``r_eff`` [m]: what the predictor-corrector's
        onset correction leaves alone (:func:`lammpsgran.timestep.onset_exit_correction`)."""
        raise NotImplementedError


@dataclass
class SpringDashpot(ContactLaw):
    """The linear laws (the Hooke family): a spring-dashpot normal force while disks overlap,
    a tangential force capped by Coulomb.  Subclasses give the collision and the NumPy force.
    """

    #: damping acts only while the overlap grows (the integrators' collision model needs it)
    loading_only: ClassVar[bool] = False
    #: how :meth:`damping_for_restitution` inverts the restitution (for derivation notes)
    damping_rule: ClassVar[str] = ("e = exp(-gamma_n t_c/2), t_c = pi/sqrt(kn/m_eff - "
                                   "gamma_n^2/4), inverted in closed form")
    #: the material table sets kn, kt and gamma_n through the 2D line contact
    #: (:func:`lammpsgran.elastic.forcelaw.hooke_from_material`, called by the plan)
    linearises_material: ClassVar[bool] = True

    @property
    def rotates(self) -> bool:
        """Friction and a tangential dashpot (or, Cundall-Strack, a spring) exert torque."""
        if self.mu == 0:
            return False
        return self.gamma_t > 0 or (self.history and getattr(self, "kt", 0.0) > 0)

    def no_torque_reason(self) -> str:
        if self.rotates:
            return ""
        if self.mu == 0:
            return "mu = 0"
        return "gamma_t = 0 and no tangential spring"

    def natural_frequency(self, pair: "Pair | float") -> float:
        """The undamped angular frequency ``w0 = sqrt(kn / m_eff)`` [rad/s] of ``pair`` (a
        :class:`~lammpsgran.laws.Pair`, or its effective mass m_eff [kg])."""
        return math.sqrt(self.kn / as_pair(pair).m_eff)

    def collision(self, pair: "Pair | float") -> tuple[float, float]:
        """``(restitution e, contact time t_c [s])`` of a head-on collision of ``pair``,
        exact (:mod:`.collision`)."""
        raise NotImplementedError

    def restitution(self, pair: "Pair | float") -> float:
        """The coefficient of restitution e of a head-on collision of ``pair`` (the first
        element of :meth:`collision`)."""
        return self.collision(pair)[0]

    def contact_time(self, pair: "Pair | float") -> float:
        """Duration [s] of a head-on collision (``pi/w0`` if the pair would stick)."""
        tc = self.collision(pair)[1]
        return tc if math.isfinite(tc) else math.pi / self.natural_frequency(pair)

    def time_unit(self, pair: "Pair | float") -> float:
        return self.contact_time(pair)

    def damping_for_restitution(self, e: float, pair: "Pair | float") -> float:
        """The ``gamma_n`` [1/s] that gives restitution ``e`` for this pair."""
        raise NotImplementedError

    def stability_mode(self, pair: "Pair | float") -> tuple[float, float]:
        return self.natural_frequency(pair), self.gamma_n

    def collision_accel(self, pair: "Pair | float"):
        """The linear laws' closed form of the 1-D model: spring and dashpot in both phases,
        ``-(kn/m_eff) x - gamma_n u`` (the loading-only dashpot of ciamarra while ``u > 0``
        only); ``tests/laws`` checks it against the form derived from :meth:`pair_force`."""
        w2, gamma = self.kn / as_pair(pair).m_eff, self.gamma_n
        if self.loading_only:
            def accel(x, u):
                return np.where(x > 0, -w2 * x - np.where(u > 0, gamma * u, 0.0), 0.0)
        else:
            def accel(x, u):
                return np.where(x > 0, -w2 * x - gamma * u, 0.0)
        return accel

    def elastic_ccel(self, overlap, rinv, r_eff=None):
        """The normal spring ``kn delta / r``; the rest of :meth:`pair_force`'s force is
        velocity-dependent (dashpot, viscous slip, the Coulomb cap it implies)."""
        return self.kn * overlap * rinv

    def elastic_energy(self, overlap, r_eff=None):
        """``kn delta^2 / 2`` [J]."""
        return 0.5 * self.kn * overlap * overlap

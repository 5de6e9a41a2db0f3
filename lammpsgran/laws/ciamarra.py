"""``ciamarra`` -- seed report eq. 11-12 (Ciamarra, Coniglio & Nicodemi, PRL 92, 194301 (2004)).

``F_n = kn delta + m_eff gamma_n v_n H(v_n)``: normal damping acts only while the disks
approach (``v_n = d(delta)/dt > 0``).  The report writes ``+ m gamma_n |v_i^n| delta(v_i^n)``
along ``n_ij`` (pointing from j to i), ``delta`` being its name for the Heaviside function and
``v_i^n = v_i . n_ij``.  Read literally, that term is on while ``v_i . n_ij > 0``, i.e. while
the disks *separate*, and it pushes them further apart: it would feed energy in, never
dissipate.  We read it as a dashpot that resists compression only: on while approaching, off
while separating, so the normal force is never attractive and the law dissipates
(``F_n v_n >= kn delta v_n`` on loading, ``=`` on unloading).
``tests/engines/numpy/test_analytic.py`` checks the restitution this reading gives, and
``tests/laws/test_laws.py`` that the literal reading would gain energy.

Shear ``F_t = min(m_eff gamma_s |v_s|, mu |F_n|)`` opposing the slip velocity, where -- unlike
the report's ``v_i . s + theta_i' R_i``, which uses disk *i*'s velocity alone -- ``v_s`` is the
*relative* tangential velocity of the two surfaces at the contact point (Galilean invariance
demands it).

Stock LAMMPS has no loading-only damping; how LAMMPS runs this law (lammpsgran's own
``gran/ciamarra`` pair style, or a ``gran/hooke`` mapping where it cannot be built) is the
LAMMPS engine's business (:mod:`lammpsgran.engines.lammps.styles`).

Seed constants (report section 2.2.2, from Ciamarra et al.): ``k = 3.2e3 kg/s^2``,
``gamma_n = 1e4 1/s``, ``gamma_s = 8e3 1/s``, ``mu = 0.28``
(:data:`lammpsgran.laws.params.SEED_KN` ...).
"""

from __future__ import annotations

import numpy as np

from lammpsgran.laws import params as P
from lammpsgran.laws.base import SpringDashpot, as_pair, register
from lammpsgran.laws.collision import ciamarra_collision, ciamarra_gamma_for_restitution
from lammpsgran.laws.contact import normal_force, viscous_coulomb


@register
class Ciamarra(SpringDashpot):
    name = "ciamarra"
    about = ("the seed's law (eq. 11-12): spring, normal dashpot only while approaching, "
             "viscous shear capped by Coulomb (Ciamarra et al. 2004)")
    parameters = (P.KN, P.GAMMA_N, P.GAMMA_T, P.MU, P.MATERIAL)
    example = {"kn": 3200.0, "gamma_n": 10000.0, "gamma_t": 8000.0, "mu": 0.28}   # the seed's
    loading_only = True
    damping_rule = ("e = exp(-gamma_n t1/2), t1 = atan2(2 w_d, gamma_n)/w_d (damped approach, "
                    "elastic rebound; overdamped branch included), inverted numerically")

    def collision(self, pair) -> tuple[float, float]:
        return ciamarra_collision(self.kn, self.gamma_n, as_pair(pair).m_eff)

    def damping_for_restitution(self, e: float, pair) -> float:
        return ciamarra_gamma_for_restitution(self.kn, as_pair(pair).m_eff, e)

    def stability_mode(self, pair) -> tuple[float, float]:
        # The loading is damped, the unloading is not, and the damped loading binds: velocity
        # Verlet's dashpot at the half-step velocity makes the loading half of an oscillation
        # grow once dt passes the damped bound, whatever the elastic unloading does.  Measured
        # with the exact law in LAMMPS (lammpsgran stability couette --dt-min 1.0e-4
        # --dt-max 1.6e-4 --cases 4 --duration 1.0): the couette's energy grew 1e24-fold at
        # 1.37e-4 s and the run stopped at 1.6e-4 s -- a threshold at 0.77-0.90 of this damped
        # bound (1.52e-4 s; flow-dt.json "stability"; the mapping's flows: 0.78-0.89 of
        # theirs) and below half the undamped 2/w = 3.11e-4 s that this method returned until
        # 2026-12 (the flow rule then took 1/8 of 3.11e-4 s).
        return self.natural_frequency(pair), self.gamma_n

    def pair_force(self, k, history=None, dt: float = 0.0, update: bool = False):
        """The exact law: ``F_n = kn delta + m_eff gamma_n (d delta/dt) H(d delta/dt)``, the
        damping on the approach rate and only while it is positive (see the module
        docstring); shear as gran/hooke with ``gamma_t = gamma_s``."""
        approach = np.minimum(k.vnnr, 0.0)       # vnnr < 0 <=> overlap growing
        ccel = normal_force(k, self.kn, self.gamma_n, approach)
        fs1, fs2 = viscous_coulomb(k, ccel, self.gamma_t, self.mu)
        return ccel, fs1, fs2, None

"""``hooke`` -- LAMMPS ``pair gran/hooke`` (Silbert et al., PRE 64, 051302 (2001)).

``F_n = kn delta + m_eff gamma_n v_n`` (damping in both phases, may turn slightly attractive
at the end of a contact), ``F_t = -min(mu |F_n|, m_eff gamma_t |v_t|) t_hat`` (viscous slip
capped by Coulomb; no tangential spring).
"""

from __future__ import annotations

from lammpsgran.laws import params as P
from lammpsgran.laws.base import SpringDashpot, as_pair, register
from lammpsgran.laws.collision import hooke_collision, hooke_gamma_for_restitution
from lammpsgran.laws.contact import normal_force, viscous_coulomb


@register
class Hooke(SpringDashpot):
    name = "hooke"
    about = ("linear spring-dashpot, viscous shear capped by Coulomb, no history (LAMMPS "
             "gran/hooke; Silbert et al. 2001)")
    parameters = (P.KN, P.GAMMA_N, P.GAMMA_T, P.MU, P.MATERIAL)
    example = {"kn": 3200.0, "gamma_n": 2000.0, "gamma_t": 8000.0, "mu": 0.28}

    def collision(self, pair) -> tuple[float, float]:
        return hooke_collision(self.kn, self.gamma_n, as_pair(pair).m_eff)

    def damping_for_restitution(self, e: float, pair) -> float:
        return hooke_gamma_for_restitution(self.kn, as_pair(pair).m_eff, e)

    def pair_force(self, k, history=None, dt: float = 0.0, update: bool = False):
        """LAMMPS ``gran/hooke``: ``F_n = kn delta + m_eff gamma_n d(delta)/dt`` (damping in
        both phases, so slightly attractive at the very end of a contact) and
        ``F_t = -min(mu |F_n|, m_eff gamma_t |v_t|) v_t/|v_t|``."""
        ccel = normal_force(k, self.kn, self.gamma_n, k.vnnr)
        fs1, fs2 = viscous_coulomb(k, ccel, self.gamma_t, self.mu)
        return ccel, fs1, fs2, None

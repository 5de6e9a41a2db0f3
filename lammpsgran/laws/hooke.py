"""``hooke`` -- LAMMPS ``pair gran/hooke`` (Silbert et al., PRE 64, 051302 (2001)).

``F_n = kn delta + m_eff gamma_n v_n`` (damping in both phases, may turn slightly attractive
at the end of a contact), ``F_t = -min(mu |F_n|, m_eff gamma_t |v_t|) t_hat`` (viscous slip
capped by Coulomb; ``kt`` is unused).
"""

from __future__ import annotations

from dataclasses import dataclass

from lammpsgran.laws.base import GranularLaw, _f, register
from lammpsgran.laws.collision import hooke_collision, hooke_gamma_for_restitution
from lammpsgran.laws.granular import normal_force, viscous_coulomb


@register
@dataclass
class Hooke(GranularLaw):
    name = "hooke"

    def collision(self, m_eff: float) -> tuple[float, float]:
        return hooke_collision(self.kn, self.gamma_n, m_eff)

    def damping_for_restitution(self, e: float, m_eff: float) -> float:
        return hooke_gamma_for_restitution(self.kn, m_eff, e)

    def lammps_pair(self, notes: dict) -> tuple[str, str]:
        return (f"gran/hooke {_f(self.kn)} NULL {_f(self.gamma_n)} {_f(self.gamma_t)} "
                f"{_f(self.mu)} 1",
                "# Hooke spring-dashpot normal force; viscous tangential force capped at mu |F_n|;\n"
                "# no history is kept (gran/hooke).")

    def pair_force(self, k, history=None, dt: float = 0.0, update: bool = False):
        """LAMMPS ``gran/hooke``: ``F_n = kn delta + m_eff gamma_n d(delta)/dt`` (damping in
        both phases, so slightly attractive at the very end of a contact) and
        ``F_t = -min(mu |F_n|, m_eff gamma_t |v_t|) v_t/|v_t|``."""
        ccel = normal_force(k, self.kn, self.gamma_n, k.vnnr)
        fs1, fs2 = viscous_coulomb(k, ccel, self.gamma_t, self.mu)
        return ccel, fs1, fs2, None

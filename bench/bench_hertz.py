"""Hertz-Mindlin, measured: its restitution against the material's, its contact time against
Hertz's closed form and v^(-1/5) in real LAMMPS and in the NumPy engine, and the sphere law it
is (as LAMMPS applies it to disks) against the line contact of elastic disks
(``lammpsgran.elastic.forcelaw``).  Not a speed benchmark: the figures the README quotes.

    .venv/bin/python bench/bench_hertz.py [--speeds 0.05,0.2,0.8] [--accuracy 1e-3]

Material: photoelastic polyurethane (E = 4 MPa, nu = 0.5), disks of 1 cm, 3 mm thick,
1200 kg/m^3 (the two-disk scene's).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

E, NU, R, T, RHO = 4.0e6, 0.5, 0.005, 0.003, 1200.0


def restitution_table() -> None:
    from lammpsgran.laws.hertz_mindlin import damping_coefficient, scaled_collision
    print("restitution: the material's e -> coeff_restitution's beta -> the law's own e "
          "(scaled 1-D model, DOP853 at 1e-12)")
    for e in (0.1, 0.3, 0.5, 0.7, 0.9, 0.99):
        beta = damping_coefficient(e)
        got = scaled_collision(beta)[0]
        print(f"  e = {e:<5g} beta = {beta:.6f}  law's e = {got:.10f}  ({got / e - 1:+.1e})")


def hertz_tc(m_eff, r_eff, e_star, v):
    dmax = (15 * m_eff * v * v / (16 * e_star * math.sqrt(r_eff))) ** 0.4
    return 2 * dmax / v * 0.4 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)


def runs(speeds, accuracy) -> None:
    import numpy as np
    from lammpsgran.analysis.collision import first_collision
    from lammpsgran.engines.orchestrator import run_scene
    from lammpsgran.laws.hertz_mindlin import effective_modulus
    es = effective_modulus(E, NU)
    print(f"\nhead-on pairs, e = 1, run.accuracy = {accuracy:g}, dt = \"auto\": contact time "
          "against Hertz's closed form")
    with tempfile.TemporaryDirectory(prefix="bench-hertz-") as tmp:
        for engine in ("lammps", "numpy"):
            got = []
            for v in speeds:
                data = {"name": "hm-pair", "domain": {"shape": "open", "width": 0.1,
                                                      "height": 0.1},
                        "particles": {"diameters": [2 * R], "density": RHO, "thickness": T,
                                      "list": [{"x": 0.044, "y": 0.05, "vx": v / 2},
                                               {"x": 0.056, "y": 0.05, "vx": -v / 2}]},
                        "contact": {"model": "hertz-mindlin", "mu": 0.0, "material": {
                            "youngs_modulus": E, "poisson_ratio": NU, "restitution": 1.0}},
                        "run": {"dt": "auto", "duration": 0.004 / v + 0.01,
                                "dump_every": 20, "accuracy": accuracy}}
                out = Path(tmp) / f"{engine}-{v}"
                m = run_scene(data, out, engine=engine, progress=False)
                c = first_collision(out)
                want = hertz_tc(c.m_eff, c.r_eff, es, v)
                got.append(c.contact_time)
                print(f"  {engine:6s} v = {v:<5g} m/s  dt = {m.dt:.3g} s  t_c = "
                      f"{c.contact_time * 1e3:.6f} ms  Hertz {want * 1e3:.6f} ms  "
                      f"({c.contact_time / want - 1:+.2e})  e = {c.restitution:.6f}")
            slope = np.polyfit(np.log(speeds), np.log(got), 1)[0]
            print(f"  {engine:6s} d ln t_c / d ln v = {slope:.5f} (Hertz: -0.2)")


def line_contact() -> None:
    from lammpsgran.elastic.forcelaw import hertz_line_approach
    from lammpsgran.laws.hertz_mindlin import effective_modulus
    es = effective_modulus(E, NU)
    weight = RHO * math.pi * R * R * T * 9.81
    print("\nthe sphere law (hertz-mindlin, what LAMMPS applies to disks) against the line "
          "contact of two elastic disks (plane stress, lammpsgran.elastic.forcelaw)")
    print(f"  load F [N]      overlap, sphere law   overlap, line contact   ratio   "
          f"(one disk's weight m g = {weight:.3g} N)")
    for f in (0.1 * weight, weight, 10 * weight, 100 * weight, 1000 * weight):
        sphere = (f / (4.0 / 3.0 * es * math.sqrt(R / 2))) ** (2.0 / 3.0)
        line = hertz_line_approach(f / T, R, E, NU)
        print(f"  {f:10.3g}      {sphere:12.4g} m       {line:12.4g} m        "
              f"{sphere / line:6.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", default="0.05,0.2,0.8")
    ap.add_argument("--accuracy", type=float, default=1e-3)
    args = ap.parse_args()
    restitution_table()
    runs([float(s) for s in args.speeds.split(",")], args.accuracy)
    line_contact()


if __name__ == "__main__":
    main()

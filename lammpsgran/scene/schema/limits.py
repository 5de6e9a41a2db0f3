"""The limits and allowed values of the scene schema (a contact law's own parameters carry
theirs: :mod:`lammpsgran.laws.params`): every number's finite, physical range
(``MIN_*``/``MAX_*``, each saying why it is where it is), the allowed names of the domain shapes,
wall kinds, wall spacings and dt rules, and the densest disk packing."""

from __future__ import annotations

import math

DT_RULES = ("auto", "collision", "flow")   # run.dt_rule (lammpsgran.plan.judge_flow)

# Every limit says why it is where it is.  They bound what the engines derive from a scene.
MIN_LENGTH, MAX_LENGTH = 1e-6, 1e4      # m: domain sizes (1 um .. 10 km)
MAX_DIAMETER = 1e2                      # m: disk and wall-disk diameters, LJ sigma
MIN_DENSITY, MAX_DENSITY = 1.0, 1e5     # kg/m^3: aerogel .. 5x osmium
MAX_SPEED = 1e4                         # m/s: initial speeds, velocities, the wheel's rim
MAX_SPIN = 1e6                          # rad/s: a disk's initial spin
MAX_WHEEL_OMEGA = 1e4                   # rad/s: the turning inner ring
MIN_DT, MAX_DT = 1e-12, 1.0             # s
MIN_ACCURACY = 1e-4                     # run.accuracy: the dt = "auto" search takes ~3 s at
                                        # 1e-4 (measured), minutes below
MAX_DURATION = 1e7                      # s
MAX_GRAVITY = 1e4                       # m/s^2: |g|
MAX_SPECIES = 100                       # particles.diameters: one LAMMPS atom type each
MAX_DISKS = 5_000_000                   # free disks: packing 1e7 hung for minutes at 1 GB
MAX_WALL_DISKS = 5_000_000              # ghost disks of the walls
MAX_STEPS = 2**31 - 1                   # one LAMMPS `run N` must fit a 32-bit int (run.cpp)
MAX_SEED = 2**63 - 1                    # TOML integers are 64-bit

SPACINGS = {"gap": 1.75, "tangent": 1.0, "overlap": 0.5}   # centre distance / wall diameter
SHAPES = ("box", "annulus", "open")
WALL_KINDS = ("ghost", "none")
HEX_PACKING = math.pi / (2 * math.sqrt(3))                 # 0.9069, densest disk packing

"""The resolved initial state both engines start from.

A :class:`System` is what a validated scene becomes once its walls are built and its disks
placed: plain arrays, no physics.  The LAMMPS deck writes it out atom by atom; the NumPy
engine integrates it directly.  Because both engines start from the very same arrays, any
difference between their trajectories is a difference in the physics they apply.

Roles
-----
``FREE`` (0)
    a disk integrated by the equations of motion.
``WALL`` (1)
    a frozen ghost disk.  It never moves.  The LAMMPS deck puts it in the ``fix freeze``
    group, and the ``gran/*`` pair styles treat such atoms as *infinitely massive*: the
    effective mass of a free-wall contact is the free disk's own mass ``m_i``.  Forces on
    it are zeroed (so the dump reports ``fx = fy = 0`` for wall disks).
``WHEEL`` (2)
    a ghost disk of the rotating inner wheel of an annulus.  It moves rigidly on a circle
    about ``wheel_center`` at ``wheel_omega`` (LAMMPS ``fix move rotate``).  It is *not*
    frozen, so its contacts use the ordinary reduced mass ``m_i m_j / (m_i + m_j)`` with the
    wheel disk's own mass.  Forces on it are kept (the torque the wheel must supply).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

FREE, WALL, WHEEL = 0, 1, 2
ROLE_NAMES = {FREE: "free", WALL: "wall", WHEEL: "wheel"}


@dataclass
class System:
    """Initial state of a 2D disk system, SI units.

    Attributes
    ----------
    x : (N, 2) array [m]
        Centre positions.
    v : (N, 2) array [m/s]
        Velocities (wheel disks: ``omega x (x - center)``).
    omega : (N,) array [rad/s]
        Angular velocity about z.
    radius : (N,) array [m]
        Radii.
    mass : (N,) array [kg]
        ``density * pi * r**2 * thickness`` (walls included).
    role : (N,) int array
        ``FREE``, ``WALL`` or ``WHEEL``.
    box : tuple of four floats [m]
        The simulation box ``(xlo, xhi, ylo, yhi)``; a disk leaving it is lost.
    wheel_center : (2,) array [m]
        The wheel's centre.
    wheel_omega : float [rad/s]
        The wheel's angular velocity, counter-clockwise positive.
    """

    x: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    role: np.ndarray
    box: tuple[float, float, float, float]
    wheel_center: np.ndarray = field(default_factory=lambda: np.zeros(2))
    wheel_omega: float = 0.0

    def __post_init__(self) -> None:
        self.x = np.asarray(self.x, dtype=float).reshape(-1, 2)
        n = len(self.x)
        self.v = np.asarray(self.v, dtype=float).reshape(n, 2)
        self.omega = np.asarray(self.omega, dtype=float).reshape(n)
        self.radius = np.asarray(self.radius, dtype=float).reshape(n)
        self.mass = np.asarray(self.mass, dtype=float).reshape(n)
        self.role = np.asarray(self.role, dtype=np.int8).reshape(n)
        self.wheel_center = np.asarray(self.wheel_center, dtype=float).reshape(2)
        self.box = tuple(float(b) for b in self.box)

    @property
    def n(self) -> int:
        return len(self.x)

    @property
    def free(self) -> np.ndarray:
        """Boolean mask of integrated disks."""
        return self.role == FREE

    def copy(self) -> "System":
        return System(self.x.copy(), self.v.copy(), self.omega.copy(), self.radius.copy(),
                      self.mass.copy(), self.role.copy(), self.box, self.wheel_center.copy(),
                      self.wheel_omega)


def atom_types(system: System) -> tuple[np.ndarray, list[dict]]:
    """LAMMPS atom types: one per distinct (role, radius), numbered from 1.

    Returns ``(types (N,) int, table)`` where ``table[k]`` describes type ``k + 1`` as
    ``{"type", "role", "radius", "mass", "count"}``.  Both engines write these types, so the
    dumps of the two agree column for column.
    """
    keys = sorted({(int(r), float(rad)) for r, rad in zip(system.role, system.radius)})
    index = {k: i + 1 for i, k in enumerate(keys)}
    types = np.array([index[(int(r), float(rad))] for r, rad in zip(system.role, system.radius)],
                     dtype=int)
    table = []
    for (role, rad), t in index.items():
        sel = types == t
        table.append({"type": t, "role": ROLE_NAMES[role], "radius": rad,
                      "mass": float(system.mass[sel][0]), "count": int(sel.sum())})
    return types, table

"""What an analysis needs to know about a run's domain, read from the run directory.

``scene.toml`` gives the domain (``box``: ``[0, W] x [0, H]``; ``annulus``: centred at the
origin between ``R_in`` and ``R_out``; ``open``: ``[0, W] x [0, H]``).  A hand-made run
directory may carry no domain (``lammpsgran.rundir.synthetic.write_rundir`` writes only
``particles.thickness``): then the domain is the box of the first frame's atoms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class DomainInfo:
    """Domain of a run, SI units.

    shape: "box" | "annulus" | "open"; bounds (xlo, xhi, ylo, yhi) [m] of the interior
    (annulus: the square around the outer circle); area [m^2] of the interior; r_in, r_out
    [m] (annulus); omega [rad/s] of the inner wheel (counter-clockwise positive; 0 if none);
    thickness [m] (``particles.thickness``, NaN if unknown); d_mean [m] the number-mean
    diameter of the free disks; solid_density [kg/m^2] the mass per disk area of the free
    disks (``density * thickness``: what turns the 2D pressure into the inertial number).
    """

    shape: str
    bounds: tuple
    area: float
    r_in: float
    r_out: float
    omega: float
    thickness: float
    d_mean: float
    d_max: float
    solid_density: float

    @property
    def is_annulus(self) -> bool:
        return self.shape == "annulus"


def domain_info(run, frame, free: np.ndarray) -> DomainInfo:
    """:class:`DomainInfo` of ``run`` from its scene and one frame (free: (N,) bool)."""
    # the file as written: a run directory made from arrays (rundir.synthetic) gives no
    # domain, and its frame's extent stands in for it
    sc = run.scene_data
    dom = sc.get("domain", {})
    shape = dom.get("shape")
    r = frame.radius[free]
    m = frame.mass[free]
    d_mean = float(2 * r.mean()) if r.size else math.nan
    d_max = float(2 * r.max()) if r.size else math.nan
    solid = float(np.sum(m) / np.sum(np.pi * r * r)) if r.size else math.nan
    thickness = float(sc.get("particles", {}).get("thickness", math.nan))
    omega = float(sc.get("walls", {}).get("inner_omega", 0.0) or 0.0)
    r_in = r_out = math.nan
    if shape == "annulus":
        r_in, r_out = float(dom["inner_radius"]), float(dom["outer_radius"])
        bounds = (-r_out, r_out, -r_out, r_out)
        area = math.pi * (r_out ** 2 - r_in ** 2)
    elif shape in ("box", "open"):
        bounds = (0.0, float(dom["width"]), 0.0, float(dom["height"]))
        area = bounds[1] * bounds[3]
    else:
        shape = "box"
        lo = (frame.x - frame.radius[:, None]).min(0)
        hi = (frame.x + frame.radius[:, None]).max(0)
        bounds = (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))
        area = (bounds[1] - bounds[0]) * (bounds[3] - bounds[2])
    return DomainInfo(shape=shape, bounds=bounds, area=area, r_in=r_in, r_out=r_out,
                      omega=omega, thickness=thickness, d_mean=d_mean, d_max=d_max,
                      solid_density=solid)


def polar_basis(x: np.ndarray):
    """Unit vectors e_r, e_theta (each (..., 2)) at points x (..., 2) about the origin."""
    rr = np.hypot(x[..., 0], x[..., 1])
    er = x / np.maximum(rr, 1e-300)[..., None]
    et = np.stack([-er[..., 1], er[..., 0]], axis=-1)
    return rr, er, et

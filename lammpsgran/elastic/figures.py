"""Stress maps like the seed's figures 5-7: ``T_rr - T_thetatheta`` and ``T_rtheta`` of each
disk in its own polar frame (origin at its centre), and polariscope images of described cases.
"""

from __future__ import annotations

import numpy as np

from lammpsgran.elastic.disk import Load, solve_disk
from lammpsgran.elastic.errors import ElasticInputError, in_range, one_of, positive
from lammpsgran.plotting import save_figure

CASES = ("diametral", "single", "three-disk", "loads")


def polar_fields(centres, radii, solutions, *, pixels=400, extent=None):
    """Sample ``T_rr - T_thetatheta`` and ``T_rtheta`` [Pa] of every disk on a pixel grid.

    Returns (diff (H, W), shear (H, W), extent); NaN outside the disks.  Polar components are
    about each disk's own centre, as in the seed's figures.
    """
    from lammpsgran.elastic.photoelastic import _grid, bounding_extent
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float)
    if extent is None:
        extent = bounding_extent(centres, radii, 0.03)
    h, W, H = _grid(extent, pixels)
    xs = extent[0] + (np.arange(W) + 0.5) * h
    ys = extent[2] + (np.arange(H) + 0.5) * h
    X, Y = np.meshgrid(xs, ys)
    diff = np.full((H, W), np.nan)
    shear = np.full((H, W), np.nan)
    for (cx, cy), R, sol in zip(centres, radii, solutions):
        inside = (X - cx) ** 2 + (Y - cy) ** 2 < R * R
        if sol is None or not inside.any():
            continue
        srr, stt, srt = sol.stress_polar(X[inside] - cx, Y[inside] - cy)
        diff[inside] = srr - stt
        shear[inside] = srt
    return diff, shear, extent


def stress_figure(centres, radii, solutions, path, *, pixels=400, title="", clip=98.0):
    """Write a PNG with ``T_rr - T_thetatheta`` and ``T_rtheta`` maps side by side.  Colour
    limits are symmetric at the ``clip`` percentile of ``|value|`` (the fields are singular at point
    loads)."""
    from lammpsgran.plotting import pyplot
    plt = pyplot()
    diff, shear, ext = polar_fields(centres, radii, solutions, pixels=pixels)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4), constrained_layout=True)
    for ax, data, name in ((axes[0], diff, r"$T_{rr} - T_{\theta\theta}$ [Pa]"),
                           (axes[1], shear, r"$T_{r\theta}$ [Pa]")):
        finite = np.abs(data[np.isfinite(data)])
        lim = float(np.percentile(finite, clip)) if finite.size else 1.0
        im = ax.imshow(data, origin="lower", extent=[1e3 * e for e in ext], cmap="RdBu_r",
                       vmin=-lim, vmax=lim, interpolation="nearest")
        ax.set_title(name)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        fig.colorbar(im, ax=ax, shrink=0.85)
    if title:
        fig.suptitle(title)
    save_figure(fig, path, dpi=80, tight=False)
    return path


def parse_load(text: str) -> Load:
    """``ANGLE:FORCE[:WIDTH[:TANGENTIAL]]`` (rad, N/m, rad or 'point', N/m) -> Load."""
    parts = text.split(":")
    if not 2 <= len(parts) <= 4:
        raise ElasticInputError("--load", text, "ANGLE:FORCE[:WIDTH[:TANGENTIAL]]")
    try:
        angle, force = float(parts[0]), float(parts[1])
        width = None if len(parts) < 3 or parts[2] in ("", "point") else float(parts[2])
        tang = float(parts[3]) if len(parts) == 4 else 0.0
    except ValueError:
        raise ElasticInputError("--load", text, "numbers ANGLE:FORCE[:WIDTH[:TANGENTIAL]]") \
            from None
    try:
        return Load(angle, force, width, tang)
    except ElasticInputError as err:
        raise ElasticInputError("--load", text, err.allowed, f"{err.parameter} = {err.value!r}") \
            from None


def case(name, *, radius=0.01, force=100.0, width=None, loads=(), balance="strict",
         modes=None, youngs_modulus=4e6, poisson_ratio=0.5):
    """A described disk case -> (centres, radii, solutions, title).

    ``diametral``: two opposite loads on the y axis (Frocht / Hondros); ``single``: one load at
    ``(R, pi/2)`` as in the seed's figure 5, which has no static solution and is balanced by
    inertia; ``three-disk``: :func:`.assembly.three_disks`; ``loads``: the given loads."""
    name = one_of("case", name, CASES)
    R = positive("radius", radius, "m")
    F = positive("force", force, "N/m")
    if width is not None:
        width = in_range("width", width, 0.0, 1.0, lo_open=True, unit="rad")
    kw = dict(modes=modes, youngs_modulus=youngs_modulus, poisson_ratio=poisson_ratio)
    if name == "diametral":
        sol = solve_disk(R, [Load(np.pi / 2, F, width), Load(-np.pi / 2, F, width)], **kw)
        return [(0.0, 0.0)], [R], [sol], f"diametral compression, P = {F:g} N/m"
    if name == "single":
        sol = solve_disk(R, [Load(np.pi / 2, F, width)], balance="inertial", **kw)
        return [(0.0, 0.0)], [R], [sol], (f"one load at pi/2, P = {F:g} N/m, balanced by "
                                          "inertia")
    if name == "three-disk":
        from lammpsgran.elastic.assembly import three_disks
        a = three_disks(R, F, width=0.05 if width is None else width, **kw)
        return a.centres, a.radii, a.solutions, f"three disks, external P = {F:g} N/m"
    if not loads:
        raise ElasticInputError("--load", None, "at least one --load with --case loads")
    sol = solve_disk(R, list(loads), balance=balance, **kw)
    return [(0.0, 0.0)], [R], [sol], f"{len(loads)} loads ({balance})"

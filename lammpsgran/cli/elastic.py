"""CLI subcommands ``photoelastic`` and ``stress`` (registered by the main CLI).

``register(subparsers)`` adds them; each sets ``func=`` to a handler taking the parsed args and
returning an exit code: 0 ok, 2 invalid input (a message naming flag, value and allowed range
on stderr).
"""

from __future__ import annotations

import sys
from pathlib import Path

from lammpsgran.elastic.errors import ElasticInputError


def _fringe(text):
    return text if text == "auto" else float(text)


def register(subparsers):
    """Add ``photoelastic`` and ``stress`` to an argparse ``add_subparsers()`` object."""
    from lammpsgran.elastic.photoelastic import STRESS_OPTIC, WAVELENGTH
    p = subparsers.add_parser(
        "photoelastic", help="dark-field circular polariscope image of a run frame (PNG)",
        description="I = sin^2(pi C t (sigma_1 - sigma_2) / lambda) in every disk, from the "
                    "disk solution loaded by the frame's contact forces (wall contacts "
                    "included; unbalanced disks balanced by inertia).")
    p.add_argument("rundir", metavar="RUNDIR", help="run directory (scene.toml, traj.dump, "
                   "contacts.dump)")
    p.add_argument("--frame", type=int, default=-1, help="frame index, 0-based; negative "
                   "from the end (default -1, the last)")
    p.add_argument("--out", default=None, help="PNG path (default RUNDIR/photoelastic_<step>"
                   ".png)")
    p.add_argument("--brightfield", action="store_true", help="parallel analyser: cos^2")
    p.add_argument("--pixels", type=int, default=1000, help="pixels along the longer side")
    p.add_argument("--modes", type=int, default=None, help="Fourier modes (with --width)")
    p.add_argument("--width", type=float, default=None, help="contacts as Gaussians of this "
                   "angular width [rad] instead of point loads")
    p.add_argument("--fringe-constant", type=_fringe, default=STRESS_OPTIC,
                   help=f"stress-optic coefficient C [1/Pa] (default {STRESS_OPTIC:g}, "
                   "PSM-4-like; fringe value lambda/C), or 'auto' (1 fringe at R/2 from a "
                   "median contact)")
    p.add_argument("--wavelength", type=float, default=WAVELENGTH,
                   help=f"light wavelength [m] (default {WAVELENGTH:g})")
    p.add_argument("--thickness", type=float, default=None,
                   help="optical thickness [m] (default: the scene's particles.thickness)")
    p.add_argument("--walls", action="store_true", help="also draw the frozen wall disks "
                   "(their supports are not in the contact list)")
    p.set_defaults(func=photoelastic_main)

    s = subparsers.add_parser(
        "stress", help="T_rr - T_thetatheta and T_rtheta maps of a described disk case (PNG)",
        description="Stress maps like the seed report's figures 5-7.")
    s.add_argument("--case", default="diametral",
                   help="diametral | single | three-disk | loads (default diametral)")
    s.add_argument("--load", action="append", default=[], metavar="ANGLE:FORCE[:WIDTH[:TANG]]",
                   help="a load (rad, N/m, rad or 'point', N/m); repeat; implies --case loads")
    s.add_argument("--balance", default="strict", help="strict | inertial (for --load)")
    s.add_argument("--radius", type=float, default=0.01, help="disk radius [m]")
    s.add_argument("--force", type=float, default=100.0, help="load per thickness [N/m]")
    s.add_argument("--width", type=float, default=None, help="Gaussian width [rad] (default "
                   "point loads; three-disk 0.05)")
    s.add_argument("--modes", type=int, default=None, help="Fourier modes")
    s.add_argument("--pixels", type=int, default=400)
    s.add_argument("--out", default="stress.png", help="PNG path (default stress.png)")
    s.add_argument("--photoelastic", default=None, metavar="FILE",
                   help="also write the polariscope image of the case")
    s.add_argument("--fringe-constant", type=_fringe, default="auto",
                   help="stress-optic coefficient [1/Pa] for --photoelastic (default auto)")
    s.add_argument("--thickness", type=float, default=0.00635, help="optical thickness [m]")
    s.set_defaults(func=stress_main)
    return subparsers


def _fail(err) -> int:
    print(f"lammpsgran: error: {err}", file=sys.stderr)
    return 2


def photoelastic_main(args) -> int:
    """Handler of ``lammpsgran photoelastic``."""
    from lammpsgran.elastic.photoelastic import render_rundir, save_png
    try:
        rundir = Path(args.rundir)
        if not rundir.is_dir():
            raise ElasticInputError("RUNDIR", str(rundir), "an existing run directory")
        img, _, info = render_rundir(rundir, args.frame, pixels=args.pixels, width=args.width,
                                     modes=args.modes, stress_optic=args.fringe_constant,
                                     wavelength=args.wavelength, thickness=args.thickness,
                                     brightfield=args.brightfield, walls=args.walls)
        out = Path(args.out) if args.out else rundir / f"photoelastic_{info['step']}.png"
        save_png(img, out)
    except ElasticInputError as err:
        return _fail(err)
    print(f"wrote {out} ({img.shape[1]}x{img.shape[0]} px, step {info['step']}, "
          f"{info['disks']} disks, {info['contacts']} contacts, C = {info['stress_optic']:.3g}"
          f" 1/Pa, t = {info['thickness']:g} m)")
    return 0


def stress_main(args) -> int:
    """Handler of ``lammpsgran stress``."""
    from lammpsgran.elastic.figures import case, parse_load, stress_figure
    from lammpsgran.elastic.photoelastic import auto_stress_optic, render, save_png
    try:
        loads = [parse_load(t) for t in args.load]
        name = "loads" if loads else args.case
        centres, radii, sols, title = case(name, radius=args.radius, force=args.force,
                                           width=args.width, loads=loads, modes=args.modes,
                                           balance=args.balance)
        stress_figure(centres, radii, sols, args.out, pixels=args.pixels, title=title)
        print(f"wrote {args.out} ({title})")
        if args.photoelastic:
            C = args.fringe_constant
            if C == "auto":
                C = auto_stress_optic([args.force], radii, args.thickness)
            img, _ = render(centres, radii, sols, pixels=args.pixels, thickness=args.thickness,
                            stress_optic=C)
            save_png(img, args.photoelastic)
            print(f"wrote {args.photoelastic} (C = {C:.3g} 1/Pa, t = {args.thickness:g} m)")
    except ElasticInputError as err:
        return _fail(err)
    return 0

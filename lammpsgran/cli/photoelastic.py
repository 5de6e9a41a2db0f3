"""``lammpsgran photoelastic RUNDIR``: the dark-field polariscope image of a run frame."""

from __future__ import annotations

from pathlib import Path

from lammpsgran.cli.common import EXIT_INPUT, EXIT_OK, error
from lammpsgran.elastic.errors import ElasticInputError


def _fringe(text):
    return text if text == "auto" else float(text)


def _fail(err) -> int:
    error(f"error: {err}")
    return EXIT_INPUT


def register(sub) -> None:
    from lammpsgran.elastic.photoelastic import STRESS_OPTIC, WAVELENGTH
    p = sub.add_parser(
        "photoelastic", help="dark-field circular polariscope image of a run frame (PNG)",
        description="I = sin^2(pi C t (sigma_1 - sigma_2) / lambda) in every disk, from the "
                    "disk solution loaded by the frame's contact forces (wall contacts "
                    "included; unbalanced disks balanced by inertia).")
    p.add_argument("rundir", metavar="RUNDIR", help="run directory (scene.toml, traj.dump, "
                   "contacts.dump)")
    p.add_argument("--frame", type=int, default=-1, help="frame index, 0-based; negative "
                   "from the end (default -1, the last)")
    p.add_argument("--out", metavar="FILE", default=None, help="PNG path (default RUNDIR/photoelastic_<step>"
                   ".png)")
    p.add_argument("--brightfield", action="store_true", help="parallel analyser: cos^2")
    p.add_argument("--pixels", type=int, default=1000, help="pixels along the longer side")
    p.add_argument("--modes", type=int, default=None, help="Fourier modes (with --width)")
    p.add_argument("--width", type=float, default=None, help="contacts as Gaussians of this "
                   "angular width [rad] instead of point loads")
    p.add_argument("--fringe-constant", type=_fringe, default="auto",
                   help="stress-optic coefficient C [1/Pa], or 'auto' (the default: 1 fringe "
                   f"at R/2 from a median contact); {STRESS_OPTIC:g} is PSM-4-like (fringe "
                   "value lambda/C)")
    p.add_argument("--raw", action="store_true", help="the bare image (one pixel per "
                   "pixel, no title or fringe scale)")
    p.add_argument("--wavelength", type=float, default=WAVELENGTH,
                   help=f"light wavelength [m] (default {WAVELENGTH:g})")
    p.add_argument("--thickness", type=float, default=None,
                   help="optical thickness [m] (default: the scene's particles.thickness)")
    p.add_argument("--walls", action="store_true", help="also draw the frozen wall disks "
                   "(their supports are not in the contact list)")
    p.set_defaults(func=cmd)


def cmd(args) -> int:
    """Handler of ``lammpsgran photoelastic``."""
    from lammpsgran.elastic.photoelastic import render_rundir, save_png, write_scaled_image
    try:
        rundir = Path(args.rundir)
        if not rundir.is_dir():
            raise ElasticInputError("RUNDIR", str(rundir), "an existing run directory")
        img, _extent, info = render_rundir(rundir, args.frame, pixels=args.pixels, width=args.width,
                                     modes=args.modes, stress_optic=args.fringe_constant,
                                     wavelength=args.wavelength, thickness=args.thickness,
                                     brightfield=args.brightfield, walls=args.walls)
        out = Path(args.out) if args.out else rundir / f"photoelastic_{info['step']}.png"
        if args.raw:
            save_png(img, out)
        else:
            write_scaled_image(img, _extent, info, out)
    except ElasticInputError as err:
        return _fail(err)
    print(f"wrote {out} ({img.shape[1]}x{img.shape[0]} px, step {info['step']}, "
          f"{info['disks']} disks, {info['contacts']} contacts, C = {info['stress_optic']:.3g}"
          f" 1/Pa ({info['exposure']}), t = {info['thickness']:g} m)")
    return EXIT_OK

"""``lammpsgran invert``: contact forces from a photoelastic image.

Two forms: ``invert RUNDIR`` renders a run frame, degrades it as asked, inverts it and scores
it against the run's own contact forces; ``invert --image IMAGE --disks DISKS.csv
--fringe-constant F --px-per-m P`` inverts an experimenter's image.  Every input is checked
before any fitting (exit 2); Ctrl-C stops between two disks (exit 130).
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

from lammpsgran.cli.common import EXIT_INPUT, EXIT_OK, EXIT_SIGINT, error


def register(sub) -> None:
    from lammpsgran.elastic.inversion.fit import DEFAULT_METHOD, METHODS
    p = sub.add_parser(
        "invert", help="contact forces from a photoelastic image (a run frame, scored "
                       "against its true forces, or your own image)",
        description="Fit every contact's normal and tangential force to the pixels of a "
                    "polariscope image (scipy.optimize.least_squares, analytic Jacobian, "
                    "G^2 start). RUNDIR: the frame is rendered, degraded as asked and scored "
                    "against the run's contact forces. --image: your image and disk table.")
    p.add_argument("rundir", metavar="RUNDIR", nargs="?", help="run directory (omit with "
                   "--image)")
    p.add_argument("--frame", type=int, default=-1, help="RUNDIR: frame index, negative from "
                   "the end (default -1)")
    p.add_argument("--noise", type=float, default=0.0, help="RUNDIR: Gaussian noise, a "
                   "fraction of full scale (e.g. 0.02)")
    p.add_argument("--blur", type=float, default=0.0, help="RUNDIR: Gaussian blur [px]")
    p.add_argument("--jitter", type=float, default=0.0, help="RUNDIR: centres and radii "
                   "handed to the fit off by up to this many px")
    p.add_argument("--quantise", type=int, default=0, metavar="BITS", help="RUNDIR: round "
                   "the image to BITS-bit grey levels (e.g. 8)")
    p.add_argument("--width", type=float, default=None, help="RUNDIR: render contacts as "
                   "Gaussians of this angular width [rad] (the fit assumes point loads)")
    p.add_argument("--seed", type=int, default=0, help="RUNDIR: seed of the noise and jitter")
    p.add_argument("--radius-px", type=float, default=30.0, help="RUNDIR: median disk radius "
                   "in pixels (default 30)")
    p.add_argument("--fringes", type=float, default=2.0, help="RUNDIR: exposure, fringes at "
                   "R/2 from a median contact (default 2)")
    p.add_argument("--image", metavar="IMAGE", help="your photoelastic image (PNG, TIFF, ...)")
    p.add_argument("--disks", metavar="DISKS.csv", help="with --image: columns x,y,r in px "
                   "(x right, y down, the image's axes)")
    p.add_argument("--fringe-constant", type=float, default=None, metavar="F",
                   help="with --image: material fringe value f_sigma [N/m] (PeGS's and "
                   "pepe's fSigma)")
    p.add_argument("--px-per-m", type=float, default=None, metavar="P",
                   help="with --image: pixels per metre")
    p.add_argument("--brightfield", action="store_true", help="bright field (parallel "
                   "polarisers): I = cos^2; default dark field")
    p.add_argument("--method", choices=METHODS, default=DEFAULT_METHOD,
                   help=f"global (each contact shared by its two disks, Newton's third law "
                   f"exact) or per-disk (as PeGS and pepe); default {DEFAULT_METHOD}")
    p.add_argument("--friction", type=float, default=None, help="bound |f_t| <= mu f_n "
                   "(default: the run's contact.mu, or walls.contact.mu where larger; 1 for "
                   "--image)")
    p.add_argument("--gap", type=float, default=None, help="candidate contacts: centre "
                   "distance < (1 + gap)(r_i + r_j) (default 0.05)")
    p.add_argument("--out", metavar="DIR", default=None, help="output directory (default "
                   "RUNDIR/inversion, or inversion/ beside IMAGE)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd)


def _check_args(args):
    from lammpsgran.errors import InputError
    if args.image is None:
        if args.rundir is None:
            raise InputError("RUNDIR", None, "a run directory, or --image IMAGE with --disks, "
                             "--fringe-constant and --px-per-m")
        for flag in ("disks", "fringe_constant", "px_per_m"):
            if getattr(args, flag) is not None:
                raise InputError(f"--{flag.replace('_', '-')}", getattr(args, flag),
                                 "only with --image (a run directory knows its own)")
        if not Path(args.rundir).is_dir():
            raise InputError("RUNDIR", args.rundir, "an existing run directory")
        for key, v, lo, hi in (("--radius-px", args.radius_px, 3.0, 400.0),
                               ("--fringes", args.fringes, 0.05, 20.0)):
            if not lo <= v <= hi:
                raise InputError(key, v, f"a number in [{lo:g}, {hi:g}]")
        return
    if args.rundir is not None:
        raise InputError("RUNDIR", args.rundir, "not with --image (one or the other)")
    for flag in ("disks", "fringe_constant", "px_per_m"):
        if getattr(args, flag) is None:
            raise InputError(f"--{flag.replace('_', '-')}", None, "required with --image")
    for flag, default in (("noise", 0.0), ("blur", 0.0), ("jitter", 0.0), ("quantise", 0),
                          ("width", None)):
        if getattr(args, flag) != default:
            raise InputError(f"--{flag}", getattr(args, flag), "only with RUNDIR (an "
                             "experiment's image is degraded already)")


def cmd(args) -> int:
    """Handler of ``lammpsgran invert``."""
    from lammpsgran.elastic.inversion.fit import Interrupted
    from lammpsgran.errors import InputError
    from lammpsgran.report.inversion import invert_image, invert_rundir
    command = "lammpsgran " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    try:
        _check_args(args)
        if args.friction is not None and not 0 <= args.friction <= 10:
            raise InputError("--friction", args.friction, "a number in [0, 10]")
        if args.gap is not None and not 0 <= args.gap <= 1:
            raise InputError("--gap", args.gap, "a number in [0, 1]")
        if args.image is None:
            from lammpsgran.elastic.inversion.degrade import Degradation
            d = Degradation(noise=args.noise, blur=args.blur, jitter=args.jitter,
                            quantise=args.quantise, width=args.width,
                            gap=0.05 if args.gap is None else args.gap, seed=args.seed)
            out = Path(args.out) if args.out else Path(args.rundir) / "inversion"
            info = invert_rundir(args.rundir, out, frame=args.frame, degradation=d,
                                 radius_px=args.radius_px, fringes=args.fringes,
                                 method=args.method, brightfield=args.brightfield,
                                 friction=args.friction, progress=not args.quiet,
                                 command=command)
            s = info["scores"]
            print(f"{s['resolved']} contacts scored ({d.label}, {args.method} fit): normal "
                  f"error median {100 * s['normal_median']:.3g}%, 90th percentile "
                  f"{100 * s['normal_p90']:.3g}%; tangential 90th {100 * s['tangential_p90']:.3g}"
                  f"% of |F|; {s['lost']} lost; {s['spurious_kept']} of {s['spurious']} "
                  f"spurious candidates kept; {s['gross']} gross errors (worst "
                  f"{s['worst_of_max_force']:.3g}x the largest true force); "
                  f"{s['seconds_per_disk']:.3g} s per disk")
            print(f"the same image as an experimenter's: {info['image_command']}")
        else:
            out = Path(args.out) if args.out else Path(args.image).resolve().parent / "inversion"
            info = invert_image(args.image, args.disks, out,
                                fringe_constant=args.fringe_constant, px_per_m=args.px_per_m,
                                brightfield=args.brightfield, method=args.method,
                                friction=args.friction, gap=args.gap,
                                progress=not args.quiet, command=command)
            print(f"{info['disks_fitted']} disks, {info['candidates']} candidate contacts "
                  f"({info['contacts_with_force']} carry force); median rms residual "
                  f"{info['residual_median']:.3g}; {info['seconds_per_disk']:.3g} s per disk")
    except Interrupted:
        error("invert: interrupted (SIGINT); nothing written for the unfinished fit")
        return EXIT_SIGINT
    except InputError as err:
        error(f"invert: {err}")
        return EXIT_INPUT
    print(f"wrote {out / 'forces.csv'}, {out / 'inversion.json'}, {out / 'inversion.html'}")
    return EXIT_OK

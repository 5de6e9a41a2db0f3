"""An experimenter's own photoelastic image and disk table, checked before any fitting.

``DISKS.csv`` has columns ``x,y,r`` in pixels in the image's own axes: x to the right, y
down, pixel (row j, column i) centred at ``(x, y) = (i, j)`` (scikit-image's, OpenCV's and
pepe-granular's convention), and optionally ``fit`` (1, the default, or 0): a row with
``fit = 0`` is a boundary -- a wall particle, a disk out of view -- that loads its
neighbours but whose own pixels are not fitted (its centre may lie outside the image).  The
image is read with Pillow: greyscale as is, 8- or 16-bit scaled to [0, 1]; a colour image by
its green channel (the band a green-filtered polariscope passes).  Internally the image is turned row 0 at the bottom (y up, :mod:`.model`), so a
tangential force counted counter-clockwise internally is counter-clockwise as the image is
viewed.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from lammpsgran.errors import InputError

MAX_IMAGE_PIXELS = 1 << 27


def load_image(path) -> np.ndarray:
    """Intensities (H, W) in [0, 1] of the image file, row 0 at the top (as stored)."""
    path = Path(path)
    if not path.is_file():
        raise InputError("--image", str(path), "an existing image file (PNG, TIFF, JPEG, BMP)")
    from PIL import Image, UnidentifiedImageError
    try:
        with Image.open(path) as im:
            im.load()
            if im.width * im.height > MAX_IMAGE_PIXELS:
                raise InputError("--image", str(path), f"at most {MAX_IMAGE_PIXELS} pixels "
                                 f"(this one is {im.width} x {im.height})")
            mode = im.mode
            if mode in ("RGB", "RGBA", "P", "CMYK", "YCbCr", "LAB", "HSV"):
                arr = np.asarray(im.convert("RGB"), dtype=float)[..., 1] / 255.0
            elif mode in ("L", "LA"):
                arr = np.asarray(im.convert("L"), dtype=float) / 255.0
            elif mode == "1":
                arr = np.asarray(im.convert("L"), dtype=float) / 255.0
            elif mode.startswith("I;16") or mode == "I":
                a = np.asarray(im, dtype=float)
                arr = a / (65535.0 if a.max(initial=0) > 255 or mode.startswith("I;16") else 255.0)
            elif mode == "F":
                arr = np.asarray(im, dtype=float)
            else:
                raise InputError("--image", str(path), f"a greyscale or colour image (mode "
                                 f"{mode} is neither)")
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError("--image", str(path), "an image file Pillow can read (PNG, TIFF, "
                         f"JPEG, BMP): {type(exc).__name__}") from None
    if arr.ndim != 2 or min(arr.shape) < 3:
        raise InputError("--image", str(path), "an image of at least 3 x 3 pixels")
    if not np.all(np.isfinite(arr)):
        raise InputError("--image", str(path), "finite pixel values")
    return np.clip(arr, 0.0, 1.0)


def load_disks(path, shape: tuple):
    """(x, y, r, fit) (N,) [px, px, px, bool] from ``DISKS.csv`` (columns x, y, r, optional
    fit; image axes), checked against the image ``shape`` (H, W): every value finite, r > 0,
    every fitted disk's centre inside the image."""
    path = Path(path)
    if not path.is_file():
        raise InputError("--disks", str(path), "an existing CSV file with columns x,y,r [px]")
    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
            fields = [f.strip().lower() for f in (csv.DictReader(open(path)).fieldnames or [])]
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError("--disks", str(path), f"a CSV text file with columns x,y,r ({exc})") \
            from None
    if not {"x", "y", "r"} <= set(fields):
        raise InputError("--disks", str(path), f"a CSV whose header has columns x, y and r "
                         f"(it has {', '.join(fields) or 'none'})")
    if not rows:
        raise InputError("--disks", str(path), "at least one disk row")
    H, W = shape
    out = np.zeros((len(rows), 3))
    fit = np.ones(len(rows), bool)
    for k, row in enumerate(rows):
        row = {(kk or "").strip().lower(): v for kk, v in row.items()}
        for c, name in enumerate("xyr"):
            text = (row.get(name) or "").strip()
            try:
                v = float(text)
            except ValueError:
                raise InputError(f"--disks row {k} {name}", text, "a number [px]") from None
            if not np.isfinite(v):
                raise InputError(f"--disks row {k} {name}", text, "a finite number [px]")
            out[k, c] = v
        if "fit" in fields:
            text = (row.get("fit") or "1").strip()
            if text not in ("0", "1"):
                raise InputError(f"--disks row {k} fit", text, "1 (fit this disk) or 0 (a "
                                 "boundary that only loads its neighbours)")
            fit[k] = text == "1"
        x, y, r = out[k]
        if r <= 0:
            raise InputError(f"--disks row {k} r", r, "a radius > 0 [px]")
        if r < 3 and fit[k]:
            raise InputError(f"--disks row {k} r", r, "a radius of at least 3 px (a smaller "
                             "disk holds too few pixels to fit its contacts)")
        if fit[k] and not (-0.5 <= x <= W - 0.5 and -0.5 <= y <= H - 0.5):
            raise InputError(f"--disks row {k}", f"x={x:g}, y={y:g}",
                             f"a centre inside the {W} x {H} image (x in [-0.5, {W - 0.5}], "
                             f"y in [-0.5, {H - 0.5}] px)")
    if not fit.any():
        raise InputError("--disks", str(path), "at least one disk with fit = 1")
    return out[:, 0], out[:, 1], out[:, 2], fit


def to_model_axes(image: np.ndarray, x, y):
    """The image turned row 0 at the bottom and the centres in those axes (:mod:`.model`)."""
    H = image.shape[0]
    return np.ascontiguousarray(image[::-1]), np.asarray(x, float), (H - 1) - np.asarray(y, float)


def image_rows(inv, x, y_up, rms) -> dict:
    """``forces.csv`` columns of an image inversion: per candidate ``i, j`` (0-based disk
    rows), ``fn, ft`` [N] (ft > 0: counter-clockwise on disk i as the image is viewed),
    ``fx, fy`` [N] the force on disk i in the image's axes (y down), the two disks' fit
    residuals."""
    cand = inv.candidates
    n = np.exp(1j * cand.angle_i)                        # i -> j, y up
    F_up = (-inv.fn + 1j * inv.ft) * n                   # on disk i
    return {"i": cand.i, "j": cand.j, "fn": inv.fn, "ft": inv.ft, "fx": F_up.real,
            "fy": -F_up.imag, "residual_i": rms[cand.i], "residual_j": rms[cand.j]}

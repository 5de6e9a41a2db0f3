"""Disks drawn straight into an RGBA image (NumPy), for figures of 10^4-10^6 disks.

A matplotlib collection of 10^5 circles spends seconds building and stroking paths whose
every disk ends up one to four pixels wide on the page; painting the pixels whose centres
fall inside each disk gives the same picture at the resolution the page shows, in one
vectorised pass.  :func:`draw_disks` paints the image and shows it with ``imshow`` in data
coordinates, so axes limits, aspect, overlays (chains, bars) and colour bars work as before.
"""

from __future__ import annotations

import math

import numpy as np

# below this many disks a vector collection is cheap and stays crisp when zoomed
RASTER_FROM = 20000


def rasterize_disks(x: np.ndarray, radius: np.ndarray, rgba: np.ndarray, extent, shape,
                    edge_rgba=None, edge_px: float = 0.0,
                    background=(1.0, 1.0, 1.0, 0.0)) -> np.ndarray:
    """An (H, W, 4) float image of the disks: a pixel takes the colour of the disk its
    centre lies in (later disks win where they overlap).

    ``x`` (N, 2) [m] centres, ``radius`` (N,) [m], ``rgba`` (N, 4) or (4,) face colours,
    ``extent`` (xlo, xhi, ylo, yhi) [m] of the image, ``shape`` (H, W) pixels, row 0 at
    ``ylo``.  ``edge_rgba`` with ``edge_px`` > 0: pixels within ``edge_px`` pixels of a rim
    take the edge colour (the outline a patch collection strokes).  Disks smaller than a
    pixel still cover the pixel of their centre, as an antialiased marker would.  Memory: one
    (N, m, m) block of pixel offsets, m the widest disk in pixels plus 2.
    """
    H, W = int(shape[0]), int(shape[1])
    xlo, xhi, ylo, yhi = (float(v) for v in extent)
    hx, hy = (xhi - xlo) / W, (yhi - ylo) / H
    img = np.empty((H, W, 4))
    img[:] = background
    x = np.asarray(x, float).reshape(-1, 2)
    radius = np.asarray(radius, float)
    if x.shape[0] == 0:
        return img
    rgba = np.broadcast_to(np.asarray(rgba, float), (x.shape[0], 4))
    # pixel (fractional) coordinates of the centres and the radius in pixels
    cx, cy = (x[:, 0] - xlo) / hx - 0.5, (x[:, 1] - ylo) / hy - 0.5
    rx, ry = radius / hx, radius / hy
    m = int(math.ceil(2 * max(float(rx.max()), float(ry.max())))) + 2
    off = np.arange(m) - m // 2
    i = np.rint(cx).astype(np.int64)[:, None, None] + off[None, None, :]   # (N, 1, m)
    j = np.rint(cy).astype(np.int64)[:, None, None] + off[None, :, None]   # (N, m, 1)
    # distance of each pixel centre from the disk centre, in radii (ellipse if hx != hy)
    du = (i - cx[:, None, None]) / rx[:, None, None]
    dv = (j - cy[:, None, None]) / ry[:, None, None]
    rho = np.sqrt(du * du + dv * dv)                                         # (N, m, m)
    inside = rho < 1.0
    centre = (np.abs(i - np.rint(cx)[:, None, None]) == 0) & (
        np.abs(j - np.rint(cy)[:, None, None]) == 0)
    inside |= centre                     # a sub-pixel disk keeps its centre pixel
    inside &= (i >= 0) & (i < W) & (j >= 0) & (j < H)
    k, a, b = np.nonzero(inside)
    ii, jj = i[k, 0, b], j[k, a, 0]
    colour = rgba[k]
    if edge_rgba is not None and edge_px > 0:
        edge = np.asarray(edge_rgba, float)
        rpx = np.minimum(rx, ry)
        # a disk a few pixels wide cannot show a rim: it takes the mean of face and outline
        # over its area (a stroke of width e is half inside: a fraction e / R of the disk),
        # the grey a stroked patch collection averages to at that scale
        small = rpx < 3.0 * edge_px
        f = np.clip(edge_px / np.maximum(rpx, 1e-12), 0.0, 1.0)[:, None]
        mixed = np.where(small[:, None], (1.0 - f) * rgba + f * edge, rgba)
        colour = mixed[k]
        rim = ~small[k] & (rho[k, a, b] > 1.0 - edge_px / np.maximum(rpx[k], 1e-12))
        colour[rim] = edge
    img[jj, ii] = colour
    return img


def draw_disks(ax, x: np.ndarray, radius: np.ndarray, rgba, *, extent, dpi: float,
               edge_rgba=None, edge_px: float = 0.0, oversample: float = 2.0,
               zorder: float = 1.0):
    """Paint the disks into an image sized to ``ax``'s box on a page saved at ``dpi``
    (times ``oversample``; ``imshow`` antialiases it down) over ``extent`` (xlo, xhi, ylo,
    yhi) [m] and show it there, keeping the axes' limits.  Call once the figure's layout
    (colour bars included) is final and the limits and aspect are set."""
    fig = ax.figure
    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    ax.apply_aspect()
    bb = ax.get_position()
    w_in, h_in = fig.get_size_inches()
    wpx = max(16, int(bb.width * w_in * dpi * oversample))
    hpx = max(16, int(bb.height * h_in * dpi * oversample))
    # square pixels over the data extent: the tighter of the two directions sets the scale
    xlo, xhi, ylo, yhi = extent
    h = max((xhi - xlo) / wpx, (yhi - ylo) / hpx)
    W, H = max(1, int(math.ceil((xhi - xlo) / h))), max(1, int(math.ceil((yhi - ylo) / h)))
    ext = (xlo, xlo + W * h, ylo, ylo + H * h)
    img = rasterize_disks(x, radius, rgba, ext, (H, W), edge_rgba=edge_rgba,
                          edge_px=edge_px * oversample)
    ax.imshow(img, origin="lower", extent=ext, interpolation="antialiased", zorder=zorder)
    ax.set_xlim(xlim)
    ax.set_ylim(ylim)
    return img

"""The contact network of a run: coordination and rattlers, the normal-force distribution and
its exponential tail, the fabric tensor, and force chains.

Per frame, over the contacts that touch a free disk (wall and wheel contacts included; a
touching pair is a row of ``contacts.dump`` with a non-zero force):

* **Coordination.** Contacts per free disk.  *Rattlers* are free disks with fewer than
  ``RATTLER_BELOW = 2`` contacts, removed iteratively (removing one can leave a neighbour
  with too few; walls are never rattlers).  ``coordination`` ``Z`` is the mean number of
  contacts of the other free disks counting only contacts with non-rattlers and walls
  (O'Hern et al., PRE 68, 011306 (2003)); ``rattler_fraction`` = rattlers / free disks;
  ``coordination_all`` the plain mean over every free disk.
* **Force distribution.** ``x = f_n / <f_n>`` for the repulsive contacts (``f_n > 0``), the
  mean taken per frame; ``pdf`` is ``P(x)`` on ``force_bins``.  The tail is fitted as the
  experiments do, on the semi-log histogram: ``ln P(x) = ln A - beta x`` by least squares
  over the bins with centres in ``[tail_from, tail_to]`` (default [1, 4]), weighted by their
  counts (Poisson: ``var ln n = 1/n``); ``force_tail`` = ``beta``.  Exponential tails are
  reported for static jammed packings -- Mueth, Jaeger & Nagel, PRE 57, 3164 (1998) (3D
  beads); Lovoll, Maloy & Flekkoy, PRE 60 (5) (1999), whose abstract gives ``beta = 1.8``
  for a static 3D pack.  Howell, Behringer & Veje, PRL 82, 5241 (1999) report (in their
  abstract) that the force distributions of the sheared 2D disks change near the
  transition; no exponent of theirs is quoted here, since their paper's body could not be
  read.
* **Fabric.** ``F = <n (x) n>`` over the contacts of non-rattlers (Satake 1982; Oda 1982;
  wall contacts included), ``n`` the unit
  normal: Cartesian ``(x, y)`` components for a box, local ``(r, theta)`` at the contact point
  for an annulus (whose Cartesian fabric is isotropic by symmetry).  ``anisotropy`` ``a = 2
  (F_1 - F_2)`` (its eigenvalues; ``tr F = 1``, so ``P(theta) = (1 + a cos 2(theta -
  theta_F)) / pi``); ``fabric_angle`` ``theta_F`` [deg] of the major direction from the
  reference axis (x, or e_r).
* **Force chains** (criterion of Peters et al., Mech. Mater. 37, 1069 (2005)): the particle
  stress ``sigma_i = (1 / pi R_i^2) sum_c f_c (x) (x_i - c)`` (compression positive); a disk
  is *loaded* when its major principal stress exceeds the mean over the free disks; two
  touching loaded disks are *linked* when the branch between them lies within
  ``chain_angle`` (default 45 deg) of both disks' major principal directions; a chain is a
  connected set of at least ``min_chain`` (default 3) linked disks.  Its length is its number
  of disks; its orientation is the major axis of its disks' gyration tensor, from the x axis
  in [0, 180) deg for a box and from the local radial direction at its centroid in [-90, 90)
  deg for an annulus (0 = radial chain, positive = turned counter-clockwise).
"""

from __future__ import annotations

import math

import numpy as np

from lammpsgran.plotting import axes_for, finish_figure

from .base import Analysis
from .errors import AnalysisInputError
from .geometry import domain_info, polar_basis

RATTLER_BELOW = 2
FORCE_BINS = np.linspace(0.0, 6.0, 31)
Z_MAX = 12
CHAIN_MAX = 40
ORIENT_BINS = 18


def rattlers(i: np.ndarray, j: np.ndarray, j_free: np.ndarray, n: int,
             below: int = RATTLER_BELOW) -> np.ndarray:
    """Iterative rattler removal.  Contacts ``(i, j)`` with ``i`` a free-disk index in
    ``[0, n)`` and ``j`` a free-disk index where ``j_free`` (else a wall).  Returns (n,)
    bool: True for rattlers."""
    rat = np.zeros(n, bool)
    while True:
        live = ~rat[i] & np.where(j_free, ~rat[np.where(j_free, j, 0)], True)
        count = np.bincount(i[live], minlength=n) + np.bincount(j[live & j_free], minlength=n)
        new = ~rat & (count < below)
        if not new.any():
            return rat
        rat |= new


class ContactNetwork(Analysis):
    """Coordination, force distribution, fabric and force chains (module docstring).

    Parameters: ``force_bins`` (edges of f/<f>), ``tail_from``, ``tail_to`` (the window of
    the exponential fit, in units of <f>), ``chain_angle`` [deg], ``min_chain`` (disks), ``blocks``.

    Results (each with ``<name>_err``): ``coordination``, ``coordination_all``,
    ``rattler_fraction``, ``z_distribution`` (Z_MAX + 1,) (fraction of non-rattlers with k
    contacts), ``force_centers``, ``pdf`` (P(f/<f>)), ``force_tail`` (beta), ``tail_amplitude``
    (A), ``tail_fraction`` (contacts above ``tail_from``), ``fabric`` (2, 2), ``anisotropy``,
    ``fabric_angle`` [deg], ``normal_angles`` / ``normal_pdf`` (contact-normal directions over
    [0, 180) deg), ``chain_lengths`` / ``chain_length_pdf`` (fraction of chains with each
    length; the last bin counts every chain of CHAIN_MAX disks or more), ``chain_angles`` /
    ``chain_angle_pdf`` [1/deg], ``chains_per_frame``, ``chain_fraction`` (free disks in a
    chain). ``last_chains``: the chains of the last analysed frame (lists of atom rows) and
    ``last_frame``, ``last_links`` (L, 2, 2) [m] their links, for drawing.
    """

    needs_contacts = True
    units = {"coordination": "1", "coordination_all": "1", "rattler_fraction": "1",
             "z_distribution": "1", "force_centers": "1", "pdf": "1", "force_tail": "1",
             "tail_fraction": "1", "tail_amplitude": "1", "fabric": "1", "anisotropy": "1",
             "fabric_angle": "deg",
             "normal_angles": "deg", "normal_pdf": "1/deg", "chain_lengths": "disks",
             "chain_length_pdf": "1", "chain_angles": "deg", "chain_angle_pdf": "1/deg",
             "chains_per_frame": "1", "chain_fraction": "1"}

    def __init__(self, run, *, force_bins=None, tail_from: float = 1.0, tail_to: float = 4.0,
                 chain_angle: float = 45.0,
                 min_chain: int = 3, blocks: int = 8, verbose: bool = False):
        super().__init__(run, blocks=blocks, verbose=verbose)
        edges = np.asarray(FORCE_BINS if force_bins is None else force_bins, dtype=float)
        if edges.ndim != 1 or edges.size < 3 or np.any(np.diff(edges) <= 0) or edges[0] < 0:
            raise AnalysisInputError("force_bins", force_bins, "increasing bin edges >= 0, at "
                                     "least 3")
        if not tail_from >= 0:
            raise AnalysisInputError("tail_from", tail_from, "a force ratio >= 0")
        if not tail_to > tail_from:
            raise AnalysisInputError("tail_to", tail_to, f"a force ratio > tail_from = "
                                     f"{tail_from}")
        if not 0 < chain_angle < 90:
            raise AnalysisInputError("chain_angle", chain_angle, "an angle in (0, 90) deg")
        if int(min_chain) != min_chain or min_chain < 2:
            raise AnalysisInputError("min_chain", min_chain, "a whole number >= 2")
        self.edges, self.tail_from, self.tail_to = edges, float(tail_from), float(tail_to)
        self.chain_angle, self.min_chain = float(chain_angle), int(min_chain)

    def _prepare(self) -> None:
        first = next(self._run.frames(), None)
        if first is None:
            raise AnalysisInputError("traj.dump", str(self._run.path), "at least one frame")
        from .contacts import Snapshot
        self.domain = domain_info(self._run, first, Snapshot(first, None, 0, 0.0,
                                                             self._run.roles()).free)
        self.polar = self.domain.is_annulus
        self.orient_edges = (np.linspace(-90, 90, ORIENT_BINS + 1) if self.polar
                             else np.linspace(0, 180, ORIENT_BINS + 1))
        self.normal_edges = np.linspace(0, 180, 37)

    # ------------------------------------------------------------------ one frame
    def _single_frame(self, snap) -> dict:
        fr, geo = snap.frame, snap.geometry
        free_rows = np.flatnonzero(snap.free)
        nf = free_rows.size
        pos = np.full(fr.id.size, -1)
        pos[free_rows] = np.arange(nf)
        i = pos[geo.i]
        jf = geo.free_pair
        j = np.where(jf, pos[geo.j], -1)
        # -- coordination
        rat = rattlers(i, np.where(jf, j, 0), jf, nf)
        live = ~rat[i] & np.where(jf, ~rat[np.where(jf, j, 0)], True)
        count = np.bincount(i[live], minlength=nf) + np.bincount(j[live & jf], minlength=nf)
        count_all = np.bincount(i, minlength=nf) + np.bincount(j[jf], minlength=nf)
        nr = ~rat
        zhist = np.bincount(np.minimum(count[nr], Z_MAX), minlength=Z_MAX + 1)
        # -- forces
        fn = geo.fn[geo.fn > 0]
        hist = np.zeros(self.edges.size - 1)
        tail = np.zeros(1)
        if fn.size:
            x = fn / fn.mean()
            hist = np.histogram(x, self.edges)[0].astype(float)
            tail[0] = np.sum(x > self.tail_from)
        # -- fabric
        n, c = geo.n[live], geo.c[live]                      # the load-bearing network
        if self.polar:
            _, er, et = polar_basis(c)
            n = np.column_stack([np.einsum("ij,ij->i", n, er), np.einsum("ij,ij->i", n, et)])
        fab = np.array([np.sum(n[:, 0] ** 2), np.sum(n[:, 1] ** 2), np.sum(n[:, 0] * n[:, 1]),
                        n.shape[0]])
        ang = np.degrees(np.arctan2(n[:, 1], n[:, 0])) % 180.0
        nh = np.histogram(ang, self.normal_edges)[0].astype(float)
        # -- chains
        chains, lengths, orients = self._chains(snap, free_rows, pos)
        self.last_chains, self.last_frame = chains, fr
        lh = np.bincount(np.minimum(lengths, CHAIN_MAX), minlength=CHAIN_MAX + 1).astype(float)
        oh = np.histogram(orients, self.orient_edges)[0].astype(float)
        return {"z": np.array([nf, rat.sum(), count[nr].sum(), nr.sum(), count_all.sum()],
                              dtype=float),
                "zhist": zhist.astype(float), "fhist": hist, "ftot": np.array([fn.size]),
                "tail": tail, "fabric": fab, "nhist": nh, "lhist": lh, "ohist": oh,
                "chains": np.array([len(chains), float(np.sum(lengths))])}

    def particle_stress(self, snap, free_rows, pos):
        """(Nf, 2, 2) [N/m] symmetric particle stress of every free disk (compression
        positive) from its contacts: ``(1 / pi R^2) sum f (x) (x_i - c)``."""
        fr, geo = snap.frame, snap.geometry
        nf = free_rows.size
        S = np.zeros((nf, 2, 2))
        arm_i = fr.x[geo.i] - geo.c
        np.add.at(S, pos[geo.i], np.einsum("ka,kb->kab", geo.f, arm_i))
        jf = geo.free_pair
        arm_j = fr.x[geo.j[jf]] - geo.c[jf]
        np.add.at(S, pos[geo.j[jf]], np.einsum("ka,kb->kab", -geo.f[jf], arm_j))
        S = 0.5 * (S + S.transpose(0, 2, 1))
        return S / (np.pi * fr.radius[free_rows] ** 2)[:, None, None]

    def _chains(self, snap, free_rows, pos):
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components
        fr, geo = snap.frame, snap.geometry
        nf = free_rows.size
        self.last_links = np.zeros((0, 2, 2))
        if nf == 0 or geo.i.size == 0:
            return [], np.zeros(0, int), np.zeros(0)
        S = self.particle_stress(snap, free_rows, pos)
        vals, vecs = np.linalg.eigh(S)
        s1, e1 = vals[:, 1], vecs[:, :, 1]                     # major (most compressive)
        loaded = s1 > s1.mean()
        jf = geo.free_pair
        a, b = pos[geo.i[jf]], pos[geo.j[jf]]
        u = geo.n[jf]
        cosmin = math.cos(math.radians(self.chain_angle))
        link = (loaded[a] & loaded[b] & (np.abs(np.einsum("ij,ij->i", u, e1[a])) >= cosmin)
                & (np.abs(np.einsum("ij,ij->i", u, e1[b])) >= cosmin))
        self.last_links = np.zeros((0, 2, 2))
        if not link.any():
            return [], np.zeros(0, int), np.zeros(0)
        g = coo_matrix((np.ones(int(link.sum())), (a[link], b[link])), shape=(nf, nf))
        _, label = connected_components(g, directed=False)
        sizes = np.bincount(label)
        la, lb = a[link], b[link]
        keep = sizes[label[la]] >= self.min_chain
        self.last_links = np.stack([fr.x[free_rows[la[keep]]], fr.x[free_rows[lb[keep]]]], 1)
        chains, lengths, orients = [], [], []
        x = fr.x[free_rows]
        # members of every label at once (one stable sort), not one scan of all Nf disks per
        # chain: that was O(Nf * chains), minutes a frame at 10^5 disks
        by_label = np.argsort(label, kind="stable")
        bounds = np.concatenate([[0], np.cumsum(sizes)])
        for lab in np.flatnonzero(sizes >= self.min_chain):
            members = by_label[bounds[lab]:bounds[lab + 1]]
            p = x[members]
            cen = p.mean(0)
            q = p - cen
            gyr = q.T @ q
            w, v = np.linalg.eigh(gyr)
            axis = v[:, 1]
            if self.polar:
                _, er, et = polar_basis(cen)
                ang = math.degrees(math.atan2(axis @ et, axis @ er))
                ang = (ang + 90.0) % 180.0 - 90.0
            else:
                ang = math.degrees(math.atan2(axis[1], axis[0])) % 180.0
            chains.append(free_rows[members])
            lengths.append(members.size)
            orients.append(ang)
        return chains, np.asarray(lengths, int), np.asarray(orients)

    # ------------------------------------------------------------------ results
    def _derive(self, m: dict) -> dict:
        nf, nrat, csum, nnr, call = m["z"]
        res = {"coordination": csum / nnr if nnr else math.nan,
               "coordination_all": call / nf if nf else math.nan,
               "rattler_fraction": nrat / nf if nf else math.nan}
        zh = m["zhist"]
        res["z_distribution"] = zh / zh.sum() if zh.sum() else zh * np.nan
        width = np.diff(self.edges)
        tot = float(m["ftot"][0])
        res["force_centers"] = 0.5 * (self.edges[1:] + self.edges[:-1])
        res["pdf"] = m["fhist"] / (tot * width) if tot else np.full(width.size, np.nan)
        res["force_tail"], res["tail_amplitude"] = self._tail_fit(res["force_centers"],
                                                                 res["pdf"], m["fhist"])
        res["tail_fraction"] = float(m["tail"][0] / tot) if tot else math.nan
        fxx, fyy, fxy, nc = m["fabric"]
        if nc:
            F = np.array([[fxx, fxy], [fxy, fyy]]) / nc
            w, v = np.linalg.eigh(F)
            res["fabric"] = F
            res["anisotropy"] = float(2 * (w[1] - w[0]))
            res["fabric_angle"] = float(math.degrees(math.atan2(v[1, 1], v[0, 1])) % 180.0)
            if self.polar and res["fabric_angle"] >= 90:
                res["fabric_angle"] -= 180.0
        else:
            res["fabric"] = np.full((2, 2), np.nan)
            res["anisotropy"] = res["fabric_angle"] = math.nan
        nh = m["nhist"]
        res["normal_angles"] = 0.5 * (self.normal_edges[1:] + self.normal_edges[:-1])
        res["normal_pdf"] = nh / (nh.sum() * np.diff(self.normal_edges)) if nh.sum() else nh
        lh, oh = m["lhist"], m["ohist"]
        nch, ndisk = m["chains"]
        res["chain_lengths"] = np.arange(CHAIN_MAX + 1)
        res["chain_length_pdf"] = lh / lh.sum() if lh.sum() else lh * np.nan
        res["chain_angles"] = 0.5 * (self.orient_edges[1:] + self.orient_edges[:-1])
        res["chain_angle_pdf"] = (oh / (oh.sum() * np.diff(self.orient_edges)) if oh.sum()
                                  else oh * np.nan)
        res["chains_per_frame"] = float(nch)
        res["chain_fraction"] = float(ndisk / nf) if nf else math.nan
        return res

    def _tail_fit(self, x, pdf, counts):
        sel = (x >= self.tail_from) & (x <= self.tail_to) & (counts > 0)
        if sel.sum() < 3:
            return math.nan, math.nan
        A = np.column_stack([np.ones(int(sel.sum())), x[sel]])
        w = counts[sel]
        c0, c1 = np.linalg.lstsq(A * np.sqrt(w)[:, None], np.log(pdf[sel]) * np.sqrt(w),
                                 rcond=None)[0]
        return float(-c1), float(math.exp(c0))

    # ------------------------------------------------------------------ plots
    def plot(self, path_or_ax=None):
        """P(f/<f>) on a log axis with its error bars and the fitted exponential tail."""
        self._require()
        fig, ax, path = axes_for(path_or_ax)
        x, p, e = self._results["force_centers"], self._results["pdf"], self._results.get("pdf_err")
        ok = p > 0
        ax.errorbar(x[ok], p[ok], yerr=None if e is None else e[ok], fmt="o", ms=3,
                    capsize=2, label="contacts")
        beta, amp = self._results["force_tail"], self._results["tail_amplitude"]
        if math.isfinite(beta):
            xx = np.linspace(self.tail_from, self.tail_to, 50)
            ax.plot(xx, amp * np.exp(-beta * xx), "r-", lw=2,
                    label=f"tail fit on [{self.tail_from:g}, {self.tail_to:g}]: beta = "
                          f"{beta:.2f} +- {self._results['force_tail_err']:.2f}")
        ax.set_yscale("log")
        ax.set_xlabel("normal force f / <f>")
        ax.set_ylabel("P(f / <f>)")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        return finish_figure(fig, path)

    def plot_chains(self, path_or_ax=None):
        """The force chains of the last analysed frame over the disks (walls grey)."""
        self._require()
        from matplotlib.collections import LineCollection, PatchCollection
        from matplotlib.patches import Circle
        from .raster import RASTER_FROM, draw_disks
        fig, ax, path = axes_for(path_or_ax, figsize=(6, 6))
        fr = self.last_frame
        raster = fr.id.size >= RASTER_FROM
        if not raster:
            ax.add_collection(PatchCollection([Circle(p, r) for p, r in zip(fr.x, fr.radius)],
                                              facecolors="0.92", edgecolors="0.6",
                                              linewidths=0.2))
        ax.add_collection(LineCollection(self.last_links, colors="crimson", linewidths=1.6,
                                         zorder=2))
        pad = float(fr.radius.max())
        lo, hi = fr.x.min(0) - pad, fr.x.max(0) + pad
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        if raster:
            # 10^5 Circle patches took ~10 s to build and draw; painted pixels show the same
            # grey disks (the layout is fixed first so the image matches the axes' pixels)
            fig.draw_without_rendering()
            draw_disks(ax, fr.x, fr.radius, (0.92, 0.92, 0.92, 1.0),
                       extent=(lo[0], hi[0], lo[1], hi[1]), dpi=110,
                       edge_rgba=(0.6, 0.6, 0.6, 1.0), edge_px=0.2 * 110 / 72)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"force chains at t = {fr.step * float(self.manifest.dt):.3g} "
                     f"s: {len(self.last_chains)} chains (>= {self.min_chain} disks)",
                     fontsize=9)
        return finish_figure(fig, path)

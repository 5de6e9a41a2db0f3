"""The run directory: the one format both engines write and every analysis reads.

::

    scene.toml      the fully resolved scene (every default filled in)
    manifest.json   what ran and how it went (:class:`lammpsgran.rundir.manifest.Manifest`)
    traj.dump       LAMMPS text dump: id type x y z vx vy vz omegaz radius mass fx fy
    contacts.dump   LAMMPS dump local: id1 id2 dist fn fnx fny ftx fty
    thermo.csv      step,time,ke_trans,ke_rot,pe

and whatever the engine that ran wrote for itself (``Engine.write_inputs``,
``Engine.artifacts``: LAMMPS's deck, the data file it reads and its log; the NumPy engine
nothing more).

``[run.dump]`` (read as :class:`DumpSpec`) may drop columns of ``traj.dump``
(always id type x y z), write fewer digits, and gzip both dumps (``traj.dump.gz``,
``contacts.dump.gz``); the readers here take any of these.  A column left out is ``None`` in
the :class:`Frame`, except ``radius`` and ``mass``, which are per atom type and restored from
the manifest's ``types`` table.  Gzipped dumps are inflated by ISA-L when the optional
``isal`` package is installed (2.5x zlib's speed; the same bytes), else by :mod:`gzip`.

``contacts.dump`` rows: ``fn`` [N] is the signed normal force (positive repulsive), ``(fnx,
fny)`` the normal force *on* ``id1``, ``(ftx, fty)`` the tangential force on ``id1``.  LAMMPS
lists every pair inside the neighbour cutoff, so rows with no force are pairs that do not
touch; :func:`iter_contacts` drops them.  Frozen wall disks are atoms, so wall contacts are
ordinary rows.  ``dist`` is the centre distance [m].
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np

TRAJ, CONTACTS, THERMO, SCENE = ("traj.dump", "contacts.dump", "thermo.csv", "scene.toml")
ATOM_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "omegaz", "radius", "mass",
                "fx", "fy")
CONTACT_COLUMNS = ("id1", "id2", "dist", "fn", "fnx", "fny", "ftx", "fty")
THERMO_COLUMNS = ("step", "time", "ke_trans", "ke_rot", "pe")
FLOAT_FMT = "%.16e"   # full double precision: engines are compared to 1e-9 of a diameter

DUMP_REQUIRED = ("id", "type", "x", "y", "z")     # MDAnalysis's LAMMPSDUMP reader needs x y z
DUMP_PAIRED = (("vx", "vy"), ("fx", "fy"))         # half a vector is no use to an analysis
FULL_PRECISION = 17                                # significant digits: %.16e, a double exactly


@dataclass(frozen=True)
class DumpSpec:
    """What the dumps of a run hold (a scene's ``[run.dump]``): ``columns`` of traj.dump in
    canonical order, ``precision`` significant digits, ``compress`` "none" or "gzip"."""

    columns: tuple = ATOM_COLUMNS
    precision: int = FULL_PRECISION
    compress: str = "none"

    @classmethod
    def of(cls, table: dict | None) -> "DumpSpec":
        """From the validated ``run.dump`` table (``columns = "all"`` is every column)."""
        t = table or {}
        cols = t.get("columns", "all")
        cols = ATOM_COLUMNS if cols == "all" else tuple(c for c in ATOM_COLUMNS if c in cols)
        return cls(cols, int(t.get("precision", FULL_PRECISION)), t.get("compress", "none"))

    @property
    def float_format(self) -> str:
        """The ``%`` format of every float in the dumps: ``precision`` significant digits
        (``"%.16e"`` at 17, a double exactly)."""
        return f"%.{self.precision - 1}e"

    @property
    def suffix(self) -> str:
        """What the dumps' file names end with: ``".gz"`` when gzipped, else ""."""
        return ".gz" if self.compress == "gzip" else ""


# ------------------------------------------------------------------------------ frames
@dataclass
class Frame:
    """One trajectory frame, rows sorted by atom id.  Arrays are (N,) or (N, 2), SI units;
    ``v``, ``omega`` and ``f`` are None when ``run.dump.columns`` left them out."""

    step: int
    box: tuple[float, float, float, float]
    id: np.ndarray
    type: np.ndarray
    x: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    f: np.ndarray


@dataclass
class ContactFrame:
    """Contacts with a non-zero force at one step; ``fn_vec``/``ft_vec`` (M, 2) act on ``id1``."""

    step: int
    id1: np.ndarray
    id2: np.ndarray
    dist: np.ndarray
    fn: np.ndarray
    fn_vec: np.ndarray
    ft_vec: np.ndarray

    @property
    def magnitude(self) -> np.ndarray:
        """|F| [N] of each contact (normal and tangential)."""
        return np.hypot(np.hypot(self.fn_vec[:, 0], self.fn_vec[:, 1]),
                        np.hypot(self.ft_vec[:, 0], self.ft_vec[:, 1]))

    def per_atom_force(self, ids: np.ndarray) -> np.ndarray:
        """Sum of contact-force magnitudes on each atom of ``ids`` (N,) [N]."""
        ids = np.asarray(ids)
        out = np.zeros(len(ids))
        if len(ids) == 0 or len(self.id1) == 0:
            return out
        order = np.argsort(ids, kind="stable")
        sorted_ids = ids[order]
        mag = self.magnitude
        for col in (self.id1, self.id2):
            k = np.clip(np.searchsorted(sorted_ids, col), 0, len(ids) - 1)
            ok = sorted_ids[k] == col
            out += np.bincount(order[k[ok]], mag[ok], len(ids))
        return out


def _box_lines(box) -> str:
    xlo, xhi, ylo, yhi = box
    return (f"ITEM: BOX BOUNDS ff ff pp\n{xlo:.16e} {xhi:.16e}\n{ylo:.16e} {yhi:.16e}\n"
            f"-5.0000000000000000e-01 5.0000000000000000e-01\n")


def _open_write(path: Path, compress: str, mode: str = "w"):
    if compress == "gzip":
        import gzip
        # level 6, zlib's default (LAMMPS's custom/gz too): 9 is ~3x slower for ~3% less.
        # Appending adds a gzip member; readers (gzip, MDAnalysis) read members as one stream
        return gzip.open(str(path) + ".gz", mode + "t", compresslevel=6)
    return open(path, mode)


class DumpWriter:
    """Writes ``traj.dump`` and ``contacts.dump`` exactly as the LAMMPS deck's dumps do,
    with the columns, digits and compression of ``dump`` (a scene's ``run.dump``; None: all
    columns, full precision, uncompressed); ``append=True``: after the frames already there,
    as a resumed run does."""

    def __init__(self, rundir: Path, dump=None, append: bool = False):
        columns = list(getattr(dump, "columns", ATOM_COLUMNS))
        self.columns = [c for c in ATOM_COLUMNS if c in columns]
        self.float_fmt = getattr(dump, "float_format", FLOAT_FMT)
        compress = getattr(dump, "compress", "none")
        mode = "a" if append else "w"
        self.traj = _open_write(Path(rundir) / TRAJ, compress, mode)
        self.contacts = _open_write(Path(rundir) / CONTACTS, compress, mode)

    def frame(self, step: int, box, ids, types, x, v, omega, radius, mass, f) -> None:
        """Append one frame to ``traj.dump`` in the writer's columns (``z`` and ``vz`` as
        0), rows in the order given: ``box`` ``(xlo, xhi, ylo, yhi)`` [m], (N,) ``ids`` and
        ``types``, (N, 2) ``x`` [m], ``v`` [m/s] and ``f`` [N], (N,) ``omega`` [rad/s],
        ``radius`` [m] and ``mass`` [kg]; every array is needed, even for a column left
        out."""
        n = len(ids)
        zeros = np.zeros(n)
        source = {"x": x[:, 0], "y": x[:, 1], "z": zeros, "vx": v[:, 0], "vy": v[:, 1],
                  "vz": zeros, "omegaz": omega, "radius": radius, "mass": mass,
                  "fx": f[:, 0], "fy": f[:, 1]}
        floats = [c for c in self.columns if c not in ("id", "type")]
        cols = np.column_stack([source[c] for c in floats]) if floats else np.zeros((n, 0))
        self.traj.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\n{_box_lines(box)}"
                        f"ITEM: ATOMS {' '.join(self.columns)}\n")
        fmt = self.float_fmt
        lines = [f"{int(a)} {int(t)} " + " ".join(fmt % c for c in row)
                 for a, t, row in zip(ids, types, cols)]
        if lines:
            self.traj.write("\n".join(lines) + "\n")

    def contact_frame(self, step: int, box, id1, id2, dist, fn, fn_vec, ft_vec) -> None:
        """Append one frame of M pair rows to ``contacts.dump`` (module docstring): (M,)
        ``id1``, ``id2``, ``dist`` [m] and signed ``fn`` [N], (M, 2) ``fn_vec`` and ``ft_vec``
        [N] on ``id1``; every row given is written (readers drop the forceless ones)."""
        m = len(id1)
        self.contacts.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{m}\n"
                            f"{_box_lines(box)}ITEM: ENTRIES {' '.join(CONTACT_COLUMNS)}\n")
        cols = np.column_stack([dist, fn, fn_vec[:, 0], fn_vec[:, 1], ft_vec[:, 0],
                                ft_vec[:, 1]]) if m else np.zeros((0, 6))
        fmt = self.float_fmt
        lines = [f"{int(a)} {int(b)} " + " ".join(fmt % c for c in row)
                 for a, b, row in zip(id1, id2, cols)]
        if lines:
            self.contacts.write("\n".join(lines) + "\n")

    def flush(self) -> None:
        """Push both dumps' buffered frames to their files."""
        self.traj.flush()
        self.contacts.flush()

    def close(self) -> None:
        """Flush and close both dumps."""
        self.traj.close()
        self.contacts.close()


class ThermoWriter:
    """``thermo.csv``: step, time [s], translational and rotational KE and potential energy [J]."""

    def __init__(self, rundir: Path, append: bool = False):
        path = Path(rundir) / THERMO
        self.fh = open(path, "a" if append and path.exists() else "w")
        if self.fh.tell() == 0:
            self.fh.write(",".join(THERMO_COLUMNS) + "\n")

    def row(self, step, time, ke_trans, ke_rot, pe) -> None:
        """Append one line: ``step``, ``time`` [s] and the energies ``ke_trans``, ``ke_rot``
        and ``pe`` [J], each float in ``%.16e`` (a double exactly)."""
        self.fh.write(f"{int(step)},{time:.16e},{ke_trans:.16e},{ke_rot:.16e},{pe:.16e}\n")

    def close(self) -> None:
        """Close ``thermo.csv`` (its rows are flushed)."""
        self.fh.close()


# ----------------------------------------------------------------------------- readers
def dump_file(rundir, name: str) -> Path:
    """``Path(rundir) / name``, or its gzipped ``name + ".gz"`` when only that exists."""
    path = Path(rundir) / name
    gz = path.with_name(path.name + ".gz")
    return gz if gz.exists() and not path.exists() else path


def dump_files(rundir) -> list[Path]:
    """Every dump file in ``rundir`` that exists, plain or gzipped (``traj.dump``,
    ``traj.dump.gz``, ``contacts.dump``, ``contacts.dump.gz``): what a resume cuts back or
    a fresh start removes, whichever ``run.dump.compress`` wrote them."""
    rundir = Path(rundir)
    return [p for name in (TRAJ, CONTACTS) for p in (rundir / name, rundir / f"{name}.gz")
            if p.exists()]


def _open_read(path: Path):
    if path.suffix == ".gz":
        # GzipFile.readline is Python code, one call per line (10^7 lines in a 10^5-disk,
        # 100-frame dump); a C BufferedReader on top splits lines itself and asks the
        # gzip stream for 1 MB at a time
        return io.BufferedReader(_UntilCut(path), buffer_size=1 << 20)
    return open(path, "rb", buffering=1 << 20)


class _UntilCut(io.RawIOBase):
    """A gzip file read chunk by chunk (``read1``) that ends where the stream was cut (a
    crash mid-write) instead of raising, keeping every byte before the cut: a buffered read
    across the cut would raise ``EOFError`` and lose the complete frames before it.

    ISA-L's inflate (the optional ``isal`` package, 2.5x zlib's speed here) reads it when
    installed; at a cut it drops the chunk it was inflating, so the stream is reopened with
    the standard library's ``gzip`` there, which gives up every byte, and read on from the
    same offset."""

    def __init__(self, path: Path):
        import zlib
        self.path, self.pos, self.cut = Path(path), 0, False
        # EOFError: the stream ends inside a member (a killed writer's unfinished member);
        # zlib.error: bytes that are no deflate data there (a file an older lammpsgran
        # resumed by appending to such a member): both end the readable stream
        self.errors: tuple = (EOFError, zlib.error)
        try:
            from isal.igzip import IGzipFile
            from isal.isal_zlib import error as isal_error
        except ImportError:
            import gzip
            self.gz, self.fallback = gzip.GzipFile(self.path, "rb"), False
        else:
            self.gz, self.fallback = IGzipFile(self.path, "rb"), True
            self.errors += (isal_error,)

    def readable(self) -> bool:
        return True

    def readinto(self, b) -> int:
        if self.cut:
            return 0
        try:
            data = self.gz.read1(len(b))
        except self.errors:
            if not self.fallback:
                self.cut = True
                return 0
            import gzip
            self.gz.close()
            self.gz, self.fallback = gzip.GzipFile(self.path, "rb"), False
            left = self.pos
            try:
                while left:
                    got = len(self.gz.read1(min(left, 1 << 20)))
                    if not got:
                        break
                    left -= got
            except self.errors:
                self.cut = True
                return 0
            return self.readinto(b)
        b[:len(data)] = data
        self.pos += len(data)
        return len(data)

    def close(self) -> None:
        self.gz.close()
        super().close()


def _skip_lines(fh, n: int) -> bool:
    """Read past ``n`` lines of ``fh`` (a buffered binary reader) without making a Python
    object per line: the newlines of each buffered block are counted in C (``bytes.count``)
    and the block consumed whole, the last one up to its n-th newline.  False when the file
    ends first (a frame cut short)."""
    while n > 0:
        buf = fh.peek(1 << 20)
        if not buf:
            return False
        c = buf.count(b"\n")
        if c < n:
            fh.read(len(buf))
            n -= c
            continue
        pos = -1
        for _ in range(n):
            pos = buf.index(b"\n", pos + 1)
        fh.read(pos + 1)
        return True
    return True


def _read_items(path: Path, kind: str, frames=None
                ) -> Iterator[tuple[int, tuple, list[str], bytes | None]]:
    """Yield (step, box, column names, rows) for each frame of a LAMMPS text dump, plain or
    gzipped, one frame in memory at a time.  ``rows`` is the frame's body as bytes, or None
    for a frame whose index is not in ``frames`` (skipped without parsing).  A frame cut
    short (a crash mid-write, a truncated gzip stream) ends the iteration."""
    from itertools import islice
    index = -1
    # past the last wanted frame nothing more is yielded: stop reading (a report that wants
    # the first frame of a 10^5-disk gzip dump need not decompress the other 100)
    last = max(frames) if frames else None
    path = Path(path)
    key0 = _steps_key(path)
    steps = []
    try:
        with _open_read(path) as fh:
            while True:
                line = fh.readline()
                if not line:
                    # read to the end: the steps of every complete frame are known now, so
                    # frame_steps need not read the file again while it is unchanged
                    if key0 is not None and _steps_key(path) == key0:
                        _remember_steps(key0, steps)
                    return
                if not line.startswith(b"ITEM: TIMESTEP"):
                    continue
                try:
                    step = int(fh.readline())
                    fh.readline()
                    n = int(fh.readline())
                    fh.readline()
                    xb = fh.readline().split()
                    yb = fh.readline().split()
                    fh.readline()
                    header = [h.decode() for h in fh.readline().split()[2:]]
                    box = (float(xb[0]), float(xb[1]), float(yb[0]), float(yb[1]))
                except (ValueError, IndexError):
                    return  # a frame header cut short by a crash: keep the complete frames
                if last is not None and index + 1 > last:
                    return
                index += 1
                if frames is not None and index not in frames:
                    if not _skip_lines(fh, n):
                        return
                    steps.append(step)
                    yield step, box, header, None
                    continue
                rows = list(islice(fh, n))
                if len(rows) < n or (n and not rows[-1].endswith(b"\n")):
                    return
                steps.append(step)
                yield step, box, header, b"".join(rows)
    except (EOFError, OSError) as exc:   # a gzip stream cut short: keep the complete frames
        if isinstance(exc, FileNotFoundError):
            raise
        return


def _table(header, rows: bytes | None) -> dict[str, np.ndarray]:
    if not rows:
        return {h: np.zeros(0) for h in header}
    import io
    try:
        import pandas as pd
    except ImportError:   # pandas is optional: NumPy's reader gives the same numbers
        data = np.loadtxt(io.BytesIO(rows), ndmin=2, usecols=range(len(header)))
    else:
        # pandas' C reader: 1.2-1.5x faster than np.loadtxt on 10^5-row frames (measured
        # here), and it parses %.16e text to the same doubles
        data = pd.read_csv(io.BytesIO(rows), sep=" ", header=None, engine="c",
                           dtype=np.float64).to_numpy()
    if data.shape[1] != len(header):   # a trailing blank from LAMMPS's line format
        data = data[:, :len(header)]
    return {h: data[:, k] for k, h in enumerate(header)}


def _type_table(rundir) -> dict[str, dict[int, float]]:
    """Per-type radius and mass from the manifest (for dumps that leave those columns out)."""
    from lammpsgran.rundir.manifest import read_manifest
    try:
        types = read_manifest(rundir).types
    except (FileNotFoundError, ValueError):
        return {}
    return {"radius": {t.type: float(t.radius) for t in types},
            "mass": {t.type: float(t.mass) for t in types}}


def _per_type(types: np.ndarray, table: dict[int, float]) -> np.ndarray | None:
    if not table:
        return None
    keys = np.array(sorted(table))
    vals = np.array([table[k] for k in keys])
    k = np.clip(np.searchsorted(keys, types), 0, len(keys) - 1)
    if not np.all(keys[k] == types):
        return None
    return vals[k]


def iter_frames(rundir, frames=None) -> Iterator[Frame]:
    """Trajectory frames of a run directory (``traj.dump`` or ``traj.dump.gz``), rows sorted
    by id, one frame in memory at a time.  ``frames``: a set of 0-based frame indices to
    parse; the others are skipped unparsed (and not yielded)."""
    per_type = None
    for step, box, header, rows in _read_items(dump_file(rundir, TRAJ), "ATOMS", frames):
        if rows is None:
            continue
        t = _table(header, rows)
        order = np.argsort(t["id"], kind="stable")
        g = {k: v[order] for k, v in t.items()}
        types = g["type"].astype(int)
        if ("radius" not in g or "mass" not in g) and per_type is None:
            per_type = _type_table(rundir)
        radius = g["radius"] if "radius" in g else _per_type(types, per_type.get("radius", {}))
        mass = g["mass"] if "mass" in g else _per_type(types, per_type.get("mass", {}))
        yield Frame(step=step, box=box, id=g["id"].astype(int), type=types,
                    x=np.column_stack([g["x"], g["y"]]),
                    v=np.column_stack([g["vx"], g["vy"]]) if "vx" in g else None,
                    omega=g.get("omegaz"), radius=radius, mass=mass,
                    f=np.column_stack([g["fx"], g["fy"]]) if "fx" in g else None)


def frame_steps(rundir, name: str = TRAJ) -> list[int]:
    """The step of every complete frame of a dump, in order (no frame parsed): a frame cut
    short by a crash is not counted, as :func:`iter_frames` does not yield it; [] when the
    dump does not exist (yet)."""
    path = dump_file(rundir, name)
    if not path.exists():
        return []
    # every figure of a report asks for the steps; reading a 300 MB gzip dump through takes
    # seconds, so the answer is kept while the file is unchanged (size and mtime), and any
    # full read of the file (a report's first pass) leaves it here too
    hit = _STEPS_CACHE.get(_steps_key(path))
    if hit is None:
        hit = [step for step, *_ in _read_items(path, "", frames=())]
    return list(hit)


_STEPS_CACHE: dict[tuple, list[int]] = {}


def _steps_key(path: Path):
    try:
        st = path.stat()
    except OSError:
        return None
    return (str(path.resolve()), st.st_size, st.st_mtime_ns)


def _remember_steps(key, steps: list[int]) -> None:
    if len(_STEPS_CACHE) > 64:
        _STEPS_CACHE.clear()
    _STEPS_CACHE[key] = list(steps)


def count_frames(rundir, name: str = TRAJ) -> int:
    """Complete frames in a dump (reads it through once without parsing the rows)."""
    return len(frame_steps(rundir, name)) if dump_file(rundir, name).exists() else sum(
        1 for _ in _read_items(dump_file(rundir, name), "", frames=()))


def iter_contacts(rundir, keep_zero: bool = False, frames=None) -> Iterator[ContactFrame]:
    """Contact frames (``contacts.dump`` or ``contacts.dump.gz``); pairs that do not touch
    are dropped.  ``frames``: 0-based frame indices to parse (the others are skipped).

    Rows are put in a canonical order (``id1 < id2``, sorted) so that frames from the two
    engines, or from different MPI decompositions, can be compared row by row.
    """
    for step, box, header, rows in _read_items(dump_file(rundir, CONTACTS), "ENTRIES", frames):
        if rows is None:
            continue
        t = _table(header, rows)
        m = len(t["id1"])
        z = np.zeros(m)
        id1, id2 = t["id1"].astype(int), t["id2"].astype(int)
        fn_vec = np.column_stack([t.get("fnx", z), t.get("fny", z)])
        ft_vec = np.column_stack([t.get("ftx", z), t.get("fty", z)])
        fn = t.get("fn", z)
        swap = id1 > id2
        id1, id2 = np.where(swap, id2, id1), np.where(swap, id1, id2)
        fn_vec[swap] *= -1
        ft_vec[swap] *= -1
        keep = np.ones(m, bool) if keep_zero else (
            (fn != 0) | (ft_vec[:, 0] != 0) | (ft_vec[:, 1] != 0))
        order = np.lexsort((id2[keep], id1[keep]))
        sel = np.flatnonzero(keep)[order]
        yield ContactFrame(step=step, id1=id1[sel], id2=id2[sel], dist=t["dist"][sel],
                           fn=fn[sel], fn_vec=fn_vec[sel], ft_vec=ft_vec[sel])


def dump_summary(rundir, n_atoms: int, frames: int) -> dict:
    """Sizes of the dumps and bytes per atom-frame (the manifest's ``dump`` entry)."""
    out = {"frames": frames, "files": {}}
    for name, key in ((TRAJ, "traj"), (CONTACTS, "contacts")):
        path = dump_file(rundir, name)
        if path.exists():
            size = path.stat().st_size
            out["files"][path.name] = size
            out[f"{key}_bytes_per_atom_frame"] = size / max(1, n_atoms * frames)
    return out


def read_thermo(rundir) -> dict[str, np.ndarray]:
    """``thermo.csv`` as columns; a torn last line (crash mid-write) is ignored."""
    path = Path(rundir) / THERMO
    cols: dict[str, list[float]] = {c: [] for c in THERMO_COLUMNS}
    if not path.exists():
        return {c: np.zeros(0) for c in THERMO_COLUMNS}
    with open(path) as fh:
        reader = csv.reader(fh)
        header = next(reader, None) or list(THERMO_COLUMNS)
        for row in reader:
            if len(row) != len(header):
                continue
            try:
                vals = [float(v) for v in row]
            except ValueError:
                continue
            for h, v in zip(header, vals):
                cols.setdefault(h, []).append(v)
    return {k: np.asarray(v) for k, v in cols.items()}

"""``manifest.json``, typed: what a run was and how it went, read and written here alone.

A :class:`Manifest` is what the orchestrator writes when a run starts, rewrites when it ends
and extends on every resume; every reader (``open_run``, ``report``, ``resume``, ``sweep``,
the analyses) gets one, never the file's dict.  Its fields::

    version         the format's version (:data:`VERSION`; a file without one is version 0)
    engine, nprocs  the engine that ran the last segment and its MPI ranks
    status          running | ok | unstable | error | interrupted | incomplete (killed)
    message         why it stopped, what to do ("" when it ran to its end)
    scene, seed     the scene's name and its packing seed
    dt, steps, steps_done, dump_every, duration, gravity
    n_atoms, n_free the atoms of the System, the free disks among them
    types           one :class:`AtomType` per LAMMPS atom type (role, radius, mass, count)
    law, wall_law   the scene's contact law and the walls' own (``[walls.contact]``; None:
                    the grains') as :meth:`ContactLaw.to_dict` records
    law_run, wall_law_run  what the engine integrated (``Engine.laws_run``): the scene's
                    laws, or a stand-in (LAMMPS without lammpsgran's plugin runs ciamarra as
                    its gran/hooke mapping); ``Run.law`` reads it
    notes           the plan's derivations (the dt rule and its numbers, the plugin's status,
                    ciamarra's mapping ...): a record for people, read by the pages
    energy_limit, choices, versions, started, checkpoint_every
    segments        one :class:`Segment` per stretch of running (a resume adds one)
    wall_time, timings, ns_per_atom_step, dump   what it cost and what it wrote
    suggested_dt    an unstable run's suggestion; signal: the signal that stopped it
    last_heartbeat  a killed run's last sign of life (:mod:`lammpsgran.rundir.lifecycle`)

Version 0 (lammpsgran 0.1, no ``version`` key) opens as it is: the walls' own law was
``notes["wall_law"]``, and there was no ``law_run``, so ``Run.law`` of a version-0 run is the
scene's law (a version-0 LAMMPS run of ciamarra that fell back to gran/hooke, where no C++
compiler was found, reads as ciamarra; its ``notes.lammps_plugin`` says what ran).  Its
``scene.toml`` is read in today's schema (:func:`lammpsgran.scene.model.upgrade_scene_data`).
A key this version does not know is kept in :attr:`Manifest.extra` and written back unchanged;
a newer version than this lammpsgran reads is refused with what to do.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

__all__ = ["MANIFEST", "VERSION", "AtomType", "Segment", "Manifest", "write_manifest",
           "read_manifest"]

MANIFEST = "manifest.json"
#: the version this lammpsgran writes
VERSION = 1


@dataclass(frozen=True)
class AtomType:
    """One LAMMPS atom type: a role ("free", "wall", "wheel") and one radius [m], its mass
    [kg] and how many atoms have it (both engines number types alike; NaN: not recorded)."""

    type: int
    role: str
    radius: float = math.nan
    mass: float = math.nan
    count: int = 0


@dataclass
class Segment:
    """One stretch of running: from ``from_step`` to ``to_step`` (None: still running, or
    killed before it could say), on ``engine`` with ``nprocs`` ranks."""

    started: str
    from_step: int
    engine: str
    nprocs: int = 1
    to_step: int | None = None
    wall_time: float | None = None
    status: str | None = None


#: fields left out of the file while they are None (a finished run has no heartbeat)
_OPTIONAL = ("wall_law", "law_run", "wall_law_run", "ns_per_atom_step", "suggested_dt",
             "signal", "last_heartbeat", "wall_time")


@dataclass
class Manifest:
    """``manifest.json`` as one typed record: what a run was and how it went, one attribute
    per field of the file (the module docstring lists them with their meaning).

    Read with :func:`read_manifest` (or ``open_run(DIR).manifest``, which also tells a
    killed run, ``incomplete``), written with :func:`write_manifest`; :meth:`to_dict` and
    :meth:`from_dict` are the file's JSON, version 0 (lammpsgran 0.1) included."""

    engine: str
    status: str = "running"
    message: str = ""
    nprocs: int = 1
    scene: str = ""
    seed: int | None = None
    dt: float = 0.0
    steps: int | None = None
    steps_done: int | None = None
    dump_every: int = 1
    duration: float | None = None
    gravity: tuple[float, float] = (0.0, 0.0)
    n_atoms: int = 0
    n_free: int = 0
    types: tuple[AtomType, ...] = ()
    law: dict = field(default_factory=dict)
    wall_law: dict | None = None
    law_run: dict | None = None
    wall_law_run: dict | None = None
    notes: dict = field(default_factory=dict)
    energy_limit: float | None = None
    choices: list[dict] = field(default_factory=list)
    versions: dict[str, str] = field(default_factory=dict)
    started: str = ""
    checkpoint_every: int | None = None
    segments: list[Segment] = field(default_factory=list)
    wall_time: float | None = None
    timings: dict[str, float] = field(default_factory=dict)
    ns_per_atom_step: float | None = None
    dump: dict = field(default_factory=dict)
    suggested_dt: float | None = None
    signal: str | None = None
    last_heartbeat: str | None = None
    version: int = VERSION
    #: keys of the file this version does not know, kept to be written back
    extra: dict = field(default_factory=dict)

    # ------------------------------------------------------------------ questions
    @property
    def n_walls(self) -> int:
        """Atoms that are not free: the frozen wall and wheel disks."""
        return self.n_atoms - self.n_free

    def roles(self) -> dict[int, str]:
        """Atom type -> role ("free", "wall", "wheel")."""
        return {t.type: t.role for t in self.types}

    @property
    def simulated_time(self) -> float | None:
        """Simulated time [s] the run covered: steps done x dt."""
        return None if self.steps_done is None else float(self.steps_done) * float(self.dt)

    @property
    def completion(self) -> str:
        """One phrase for how far the run got: "complete (N steps)", "incomplete (stopped
        at step N of M)", "interrupted by SIGINT at step N of M", ..."""
        done, total = self.steps_done, self.steps
        of = f"step {done if done is not None else '?'} of {total}"
        if self.status == "ok":
            return f"complete ({done} steps)"
        if self.status == "incomplete":
            return f"incomplete (stopped at {of})"
        if self.status == "interrupted":
            return f"interrupted by {self.signal or 'a signal'} at {of}"
        if self.status == "running":
            return f"running (at {of})"
        return f"{self.status} (stopped at {of})"

    # ------------------------------------------------------------------ the file
    def to_dict(self) -> dict:
        """The file's dict: every field (optional ones only when set), the unknown keys of
        :attr:`extra` written back as they were."""
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "extra"}
        d["types"] = [asdict(t) for t in self.types]
        d["segments"] = [{k: v for k, v in asdict(s).items() if v is not None}
                         for s in self.segments]
        d["gravity"] = list(self.gravity)
        for k in _OPTIONAL:
            if d[k] is None:
                del d[k]
        return {**self.extra, **d}

    @classmethod
    def from_dict(cls, d: dict) -> "Manifest":
        """A manifest from its file's dict, of any version up to :data:`VERSION`."""
        d = dict(d)
        version = int(d.pop("version", 0))
        if version > VERSION:
            raise ValueError(f"manifest.json: version {version} is newer than this lammpsgran "
                             f"reads ({VERSION}); upgrade lammpsgran")
        if version == 0:
            notes = dict(d.get("notes") or {})
            if "wall_law" in notes and "wall_law" not in d:
                d["wall_law"] = notes.pop("wall_law")
            d["notes"] = notes
        names = {f.name for f in fields(cls)} - {"extra", "version"}
        known = {k: d.pop(k) for k in list(d) if k in names}
        if "types" in known:
            known["types"] = tuple(AtomType(**{k: v for k, v in t.items()
                                               if k in AtomType.__dataclass_fields__})
                                   for t in known["types"] or ())
        if "segments" in known:
            known["segments"] = [Segment(**{k: v for k, v in s.items()
                                            if k in Segment.__dataclass_fields__})
                                 for s in known["segments"] or ()]
        if "gravity" in known:
            known["gravity"] = tuple(float(g) for g in known["gravity"])
        known.setdefault("engine", "")
        return cls(**known, version=version, extra=d)


def _json_default(o):
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_manifest(rundir, manifest: Manifest) -> None:
    """Write ``manifest.json`` atomically (a reader never sees half a file)."""
    path = Path(rundir) / MANIFEST
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(manifest.to_dict(), indent=2, sort_keys=True,
                              default=_json_default) + "\n")
    os.replace(tmp, path)


def read_manifest(rundir) -> Manifest:
    """``manifest.json`` as written.  A run whose process was killed still says ``running``
    here; :func:`lammpsgran.rundir.lifecycle.read_manifest` (what ``open_run`` and the
    commands read) says ``incomplete`` with the step and wall time it reached."""
    path = Path(rundir) / MANIFEST
    if not path.exists():
        raise FileNotFoundError(f"{rundir} is not a run directory: no {MANIFEST}")
    return Manifest.from_dict(json.loads(path.read_text()))

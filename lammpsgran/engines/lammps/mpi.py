"""Load MPICH's ``libmpi.so.12`` from the ``mpich`` wheel before LAMMPS needs it.

The ``lammps`` wheel's ``liblammps.so`` links against ``libmpi.so.12`` but carries no copy and no
RPATH to one; the ``mpich`` wheel installs it under ``<prefix>/lib``, which the dynamic loader
does not search.  Loading it once with ``RTLD_GLOBAL`` makes the symbol resolution of the later
``dlopen`` of ``liblammps.so`` succeed, so users never set ``LD_LIBRARY_PATH``.
"""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path

_LOADED: str | None = None


def libmpi_candidates() -> list[Path]:
    """Places the mpich wheel may have put ``libmpi.so.12``, most likely first."""
    prefixes = [Path(sys.prefix), Path(sys.base_prefix)]
    try:  # the wheel's own record knows exactly where its files went
        from importlib.metadata import files
        for f in files("mpich") or []:
            if f.name == "libmpi.so.12":
                prefixes.insert(0, Path(f.locate()).parent.parent)
    except Exception:
        pass
    out = []
    for p in prefixes:
        for sub in ("lib", "lib64"):
            cand = p / sub / "libmpi.so.12"
            if cand not in out:
                out.append(cand)
    return out


def mpi_lib_dir() -> Path | None:
    """Directory holding ``libmpi.so.12`` (for the environment of ``lmp``/``mpiexec`` children)."""
    for cand in libmpi_candidates():
        if cand.exists():
            return cand.parent
    return None


def ensure_libmpi() -> str:
    """Load ``libmpi.so.12`` globally; return its path.  Raises a clear error if it is missing."""
    global _LOADED
    if _LOADED:
        return _LOADED
    tried = []
    for cand in libmpi_candidates():
        tried.append(str(cand))
        if cand.exists():
            ctypes.CDLL(str(cand), mode=ctypes.RTLD_GLOBAL)
            _LOADED = str(cand)
            return _LOADED
    try:  # a system MPICH on the loader's path works too
        ctypes.CDLL("libmpi.so.12", mode=ctypes.RTLD_GLOBAL)
        _LOADED = "libmpi.so.12"
        return _LOADED
    except OSError:
        pass
    raise ImportError(
        "LAMMPS needs MPICH's libmpi.so.12, which was not found. Install the 'mpich' wheel in "
        f"this environment (pip install mpich). Looked in: {', '.join(tried)}")


def child_env() -> dict:
    """Environment for ``lmp``/``mpiexec`` subprocesses: the mpich lib dir on LD_LIBRARY_PATH."""
    env = dict(os.environ)
    d = mpi_lib_dir()
    if d is not None:
        env["LD_LIBRARY_PATH"] = os.pathsep.join(
            [str(d)] + [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p])
    return env


def import_lammps():
    """``import lammps`` after loading libmpi; the one place the module is imported."""
    ensure_libmpi()
    import lammps  # noqa: PLC0415  (heavy, and needs libmpi first)
    return lammps

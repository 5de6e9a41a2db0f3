"""The C++ pair styles lammpsgran compiles for LAMMPS, and their build.

``gran/ciamarra`` (``pair_gran_ciamarra.{h,cpp}`` + the plugin entry
``plugin_gran_ciamarra.cpp``) is the seed's Ciamarra law exactly, and ``gran/hooke/typed``
(the same library) is LAMMPS's ``gran/hooke`` with per-type-pair coefficients (a wall's own
contact, ``[walls.contact]``); the LAMMPS rendering of a law that needs such a style names it
(:mod:`lammpsgran.engines.lammps.styles`) and the deck loads the library with ``plugin load
PATH`` (the ``lammps`` wheel has the PLUGIN package).

Built for the user, never by hand: the first deck that needs a style compiles it once per
LAMMPS version and source hash into a per-user cache, with the system C++ compiler against the
headers the ``lammps`` wheel ships (``lammps/include/lammps``) and the ``mpi.h`` the ``mpich``
wheel puts in the environment's ``include/``::

    g++ -std=c++17 -O2 -fPIC -shared -DLAMMPS_SMALLBIG -I<lammps headers> -I<mpi.h dir> \\
        -o gran_ciamarra.so pair_gran_ciamarra.cpp plugin_gran_ciamarra.cpp

The library is not linked against ``liblammps.so``: its LAMMPS and MPI symbols resolve from
the process that loads it (the in-process ``lammps`` module loads both with ``RTLD_GLOBAL``;
the wheel's ``lmp`` links them), so one library serves both.

* Cache: ``$LAMMPSGRAN_PLUGINS`` (a directory), else ``$XDG_CACHE_HOME/lammpsgran/plugins``,
  else ``~/.cache/lammpsgran/plugins``; inside it ``<lammps version>-<source hash>/``.
* Compiler: ``$CXX``, else ``g++``, else ``c++`` on ``PATH``.
* Written to a temporary name and renamed into place, so concurrent first runs (a sweep's
  workers) never load half a library.
* No compiler, or a build that fails: :func:`ensure` says why (never raises), and the law
  falls back to what stock LAMMPS has (ciamarra: the ``gran/hooke`` mapping) with a warning.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path

#: style name -> (library stem, its source files in this package)
_FILES = ("pair_gran_ciamarra.h", "pair_gran_ciamarra.cpp", "plugin_gran_ciamarra.cpp")
STYLES = {
    "gran/ciamarra": ("gran_ciamarra", _FILES),
    # gran/hooke with per-type-pair coefficients ([walls.contact]): the same library
    "gran/hooke/typed": ("gran_ciamarra", _FILES),
}
FLAGS = ("-std=c++17", "-O2", "-fPIC", "-shared", "-DLAMMPS_SMALLBIG")
BUILD_TIMEOUT = 300   # s; a normal build takes ~1 s


class PluginBuildError(RuntimeError):
    """The plugin could not be built; ``str(exc)`` says why (and what to do)."""


@dataclass(frozen=True)
class PluginStatus:
    """What the deck can use for one style: ``library`` (absolute path) when ``available``,
    else ``reason`` says why not; ``warning`` what the fallback LAMMPS runs then costs (set
    by the deck for its plan).  The manifest records it as ``notes["lammps_plugin"]``
    (:meth:`to_dict`, :meth:`of`)."""

    style: str
    available: bool
    library: str = ""
    reason: str = ""
    lammps_version: str = ""
    source_hash: str = ""
    built: bool = False      # compiled by this call (False: found in the cache)
    warning: str = ""

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def of(cls, record: dict | None) -> "PluginStatus | None":
        """The status a manifest records (None: the run needed no plugin)."""
        if not record:
            return None
        names = cls.__dataclass_fields__
        return cls(**{k: v for k, v in record.items() if k in names})


def _style(style: str) -> tuple[str, tuple[str, ...]]:
    try:
        return STYLES[style]
    except KeyError:
        raise ValueError(f"plugin style {style!r}: lammpsgran builds "
                         + ", ".join(repr(s) for s in STYLES)) from None


def sources(style: str = "gran/ciamarra") -> list[Path]:
    """The C++ files of ``style`` (to build, or to drop into a LAMMPS source tree)."""
    _, files = _style(style)
    here = resources.files(__name__)
    return [Path(str(here / f)) for f in files]


def cache_dir() -> Path:
    """Absolute (decks run in their own directory and name the library by its path)."""
    env = os.environ.get("LAMMPSGRAN_PLUGINS")
    if env:
        return Path(env).expanduser().resolve()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return (Path(base).expanduser() / "lammpsgran" / "plugins").resolve()


def _lammps_package_dir() -> Path | None:
    import importlib.util
    spec = importlib.util.find_spec("lammps")
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(list(spec.submodule_search_locations)[0])


def lammps_version() -> str:
    """The installed ``lammps`` wheel's version (its metadata: no LAMMPS is started)."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("lammps")
    except PackageNotFoundError:
        return "unknown"


def lammps_include() -> Path | None:
    """``lammps/include/lammps`` of the wheel (holds ``pair.h``), or None."""
    pkg = _lammps_package_dir()
    inc = pkg / "include" / "lammps" if pkg else None
    return inc if inc and (inc / "pair.h").is_file() else None


def mpi_include() -> Path | None:
    """The directory of the ``mpi.h`` the ``mpich`` wheel installs (the environment's
    ``include/``), or None."""
    for prefix in (sys.prefix, sys.base_prefix):
        inc = Path(prefix) / "include"
        if (inc / "mpi.h").is_file():
            return inc
    return None


def compiler() -> list[str] | None:
    """The C++ compiler command: ``$CXX`` (may hold flags), else ``g++``, else ``c++``."""
    env = os.environ.get("CXX", "").split()
    if env:
        return env if shutil.which(env[0]) else None
    for name in ("g++", "c++"):
        found = shutil.which(name)
        if found:
            return [found]
    return None


def source_hash(style: str = "gran/ciamarra") -> str:
    """SHA-256 (first 12 hex digits) of the style's sources and the compile flags."""
    h = hashlib.sha256(" ".join(FLAGS).encode())
    for f in sources(style):
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:12]


def library_path(style: str = "gran/ciamarra", out: Path | None = None) -> Path:
    """Where the library of ``style`` for this LAMMPS and these sources lives (``out``: a
    directory of the user's choice instead of the cache)."""
    stem, _ = _style(style)
    if out is not None:
        return Path(out).expanduser().resolve() / f"{stem}.so"
    return cache_dir() / f"{lammps_version()}-{source_hash(style)}" / f"{stem}.so"


def compile_command(style: str, target: Path, lammps_inc: Path, mpi_inc: Path | None,
                    cxx: list[str]) -> list[str]:
    cpp = [str(f) for f in sources(style) if f.suffix == ".cpp"]
    incs = [f"-I{lammps_inc}"] + ([f"-I{mpi_inc}"] if mpi_inc else [])
    return [*cxx, *FLAGS, *incs, "-o", str(target), *cpp]


def build(style: str = "gran/ciamarra", *, lammps_include_dir=None, mpi_include_dir=None,
          out=None, force: bool = False) -> Path:
    """Compile ``style`` (unless its library is already there and not ``force``); returns the
    library's path.  Raises :class:`PluginBuildError` saying what is missing or what the
    compiler said."""
    target = library_path(style, out)
    if target.is_file() and not force:
        return target
    cxx = compiler()
    if cxx is None:
        raise PluginBuildError("no C++ compiler found (set CXX, or install g++)")
    linc = Path(lammps_include_dir) if lammps_include_dir else lammps_include()
    if linc is None or not (linc / "pair.h").is_file():
        where = linc or "the lammps wheel has no include/lammps"
        raise PluginBuildError(f"LAMMPS headers not found ({where}): give --lammps-include "
                               "DIR (the directory holding pair.h)")
    minc = Path(mpi_include_dir) if mpi_include_dir else mpi_include()
    if minc is not None and not (minc / "mpi.h").is_file():
        raise PluginBuildError(f"--mpi-include {minc}: no mpi.h there")
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=".so", dir=target.parent)
    os.close(fd)
    cmd = compile_command(style, Path(tmp), linc, minc, cxx)
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=BUILD_TIMEOUT)
        if res.returncode != 0:
            tail = "\n".join((res.stderr or res.stdout).strip().splitlines()[-12:])
            raise PluginBuildError(f"{cxx[0]} failed (exit {res.returncode}):\n{tail}")
        os.replace(tmp, target)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise PluginBuildError(f"{cxx[0]} could not run: {exc}") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target


_STATUS: dict[tuple, PluginStatus] = {}


def ensure(style: str = "gran/ciamarra") -> PluginStatus:
    """The library of ``style``, built at first need; never raises (a failure is a status
    with its ``reason``).  Remembered per process, keyed by what the build depends on (so a
    test that hides the compiler sees a fresh answer)."""
    memo = (style, cache_dir(), os.environ.get("CXX", ""), os.environ.get("PATH", ""))
    if memo in _STATUS:
        return _STATUS[memo]
    version, digest = lammps_version(), source_hash(style)
    path = library_path(style)
    try:
        built = not path.is_file()
        path = build(style)
        status = PluginStatus(style, True, str(path), "", version, digest, built)
    except PluginBuildError as exc:
        status = PluginStatus(style, False, "", str(exc), version, digest)
    _STATUS[memo] = status
    return status


def build_instructions(style: str = "gran/ciamarra") -> str:
    """How a user gets the library on another machine (comment lines of the deck)."""
    stem, files = _style(style)
    return (f"`lammpsgran plugin build --out DIR` writes DIR/{stem}.so (edit the path below);\n"
            f"# or copy {files[0]} and {files[1]} (`lammpsgran plugin path --sources`)\n"
            "# into src/GRANULAR/ of a LAMMPS source tree, build it, and delete the plugin line")

"""Fuzz the command line: whatever a user types, the only outcomes are exit 0, 2 or 3.

Hypothesis generates ``--set KEY=VALUE`` strings (known keys and random ones; extreme floats
down to 5e-324 and up to 1e308 and beyond, nan, inf, huge integers, wrong types, TOML arrays
and tables, unicode, empty values, malformed assignments) and whole argument vectors, and
runs them through ``lammpsgran.cli.main.main`` in this process on ``check`` (which builds the
whole plan: packing, law, dt, steps, energy limit, without running) and ``deck`` (which also
renders the deck).  Exit 1 (an unexpected exception) or a traceback fails the test.

For speed the limits are lowered for the test (300 free disks, 3000 wall disks instead of 5
million, ``lammpsgran.scene.schema.rules.MAX_DISKS``: a generated domain of 1 m otherwise packs thousands of
disks per case; and dt = "auto" refused beyond critical damping instead of 10x, where its
search takes seconds).  The contract checked is the same: a scene beyond a
limit is an exit-2 error naming a key.  Each test prints how many cases it ran and how long.
"""

from __future__ import annotations

import time

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from lammpsgran.cli.main import main  # noqa: E402

# Cases per test of `check` (each builds the whole plan: packing, the dt = "auto" search;
# 1000 take ~15 s since run.accuracy >= 1e-4 bounds the search); `deck` draws a quarter as
# many.  LAMMPSGRAN_FUZZ_CASES=20000 hunts deeper.
import os  # noqa: E402

CASES = int(os.environ.get("LAMMPSGRAN_FUZZ_CASES", 1000))

ALLOWED = {0, 2, 3}
SCENES = ["two-disk", "bounce", "rest", "lj-pair", "box"]

KNOWN_KEYS = [
    "name", "description",
    "domain.shape", "domain.width", "domain.height", "domain.inner_radius",
    "domain.outer_radius",
    "walls.kind", "walls.spacing", "walls.diameter", "walls.inner_omega",
    "particles.count", "particles.packing_fraction", "particles.diameters",
    "particles.fractions", "particles.density", "particles.thickness", "particles.seed",
    "particles.speed", "particles.list",
    "contact.model", "contact.kn", "contact.kt", "contact.gamma_n", "contact.gamma_t",
    "contact.mu", "contact.epsilon", "contact.sigma", "contact.cutoff", "contact.material",
    "contact.material.youngs_modulus", "contact.material.poisson_ratio",
    "contact.material.restitution",
    "run.dt", "run.steps", "run.duration", "run.dump_every", "run.gravity", "run.accuracy",
    "run.checkpoint_every",
]

EXTREME = [
    "1e308", "-1e308", "1.7976931348623157e308", "1e309", "-1e309", "5e-324", "-5e-324",
    "1e-308", "2.2250738585072014e-308", "0", "-0.0", "0.0", "1", "-1", "nan", "+nan", "-nan",
    "inf", "-inf", "+inf", "9" * 400, "2147483647", "2147483648", str(2**63), str(2**63 - 1),
    str(-2**63 - 1), str(2**64), "0x10", "0o7", "0b1", "1_000", "1e", "e1", ".5", "5.", "1.5",
    "0.9069", "0.907", "0.5", "0.99", "1e-4", "true", "false", '""', '"auto"', "auto", "[]",
    "[0]", "[1e308]", "[1e308, 1e308]", "[0, -1e308]", "[nan, nan]", "[inf, 0]", "[[1]]",
    "[1, 2, 3]", '["a"]', "{}", "{a = 1}", "{youngs_modulus = 1e308, poisson_ratio = 0.5, "
    "restitution = 1}", "{youngs_modulus = 4e6, poisson_ratio = 0.4, restitution = 0.8}",
    '[{x = 0.05, y = 0.05}]', '[{x = 1e308, y = 0}]', '[{x = nan, y = 0.05, diameter = 0}]',
    "'x'", '"gap"', "gap", "tangent", "overlap", '"box"', '"annulus"', '"open"', "hooke",
    '"lennard-jones"', '"cundall-strack"', '"ciamarra"', "∞", "½", "１", "٣", "😀", "", " ",
    "=", "==", "[", "]", "{", '"', "\\", "\n", "\t1", "1 2", "1,2", "1979-05-27", "07:32:00",
]

floats_as_text = st.floats(allow_nan=True, allow_infinity=True).map(repr)
values = st.one_of(
    st.sampled_from(EXTREME), floats_as_text,
    st.integers(min_value=-2**70, max_value=2**70).map(str),
    st.text(max_size=12),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=3).map(
        lambda xs: "[" + ", ".join(repr(x) for x in xs) + "]"),
)
keys = st.one_of(
    st.sampled_from(KNOWN_KEYS), st.sampled_from(KNOWN_KEYS),    # weighted to real keys
    st.text(max_size=12),
    st.builds(lambda a, b: f"{a}.{b}", st.sampled_from(["run", "domain", "particles",
                                                         "contact", "walls", "x"]),
              st.text(max_size=8)),
)
NUMERIC_KEYS = [k for k in KNOWN_KEYS if k.split(".")[-1] not in (
    "name", "description", "shape", "kind", "model", "list", "material")]
numbers = st.one_of(
    st.sampled_from([v for v in EXTREME if v.lstrip("+-").replace(".", "").replace("e", "")
                     .replace("-", "").isdigit()]),
    st.floats(min_value=-1e3, max_value=1e3).map(repr),
    st.floats(min_value=1e-12, max_value=1e12).map(repr),
    st.integers(min_value=0, max_value=10**6).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
)
set_strings = st.one_of(
    st.builds(lambda k, v: f"{k}={v}", keys, values),
    # a number on a numeric key: mostly valid TOML and the right type, so the extreme
    # magnitudes reach the derived quantities of the plan (masses, dt, steps, energies)
    st.builds(lambda k, v: f"{k}={v}", st.sampled_from(NUMERIC_KEYS), numbers),
    st.builds(lambda k, v: f"{k}={v}", st.sampled_from(NUMERIC_KEYS), numbers),
    st.text(max_size=20),                      # no '=' at all, or several
)


@pytest.fixture(autouse=True)
def small_limits(monkeypatch):
    import lammpsgran.plan as plan
    from lammpsgran.converters import nonnegative_int
    from lammpsgran.scene import schema as S
    from lammpsgran.scene.schema import rules        # the rules read the limits they check
    monkeypatch.setattr(rules, "MAX_DISKS", 300)      # the packing-fraction rule's limit
    monkeypatch.setattr(rules, "MAX_WALL_DISKS", 3000)
    # particles.count's converter holds its limit: a test-sized one in its place
    count = S.field_of("particles.count")
    old_check = count.check
    object.__setattr__(count, "check", nonnegative_int(300).with_unit(count.unit))
    # an overdamped contact (disks that stick) makes dt = "auto" walk its search down for
    # 3-7 s per case between 1x and the 10x critical damping it accepts
    monkeypatch.setattr(plan, "MAX_AUTO_DAMPING", 1.0)
    yield
    object.__setattr__(count, "check", old_check)


class Count:
    def __init__(self):
        self.n, self.t0, self.codes = 0, time.perf_counter(), {}

    def add(self, code):
        self.n += 1
        self.codes[code] = self.codes.get(code, 0) + 1

    def report(self, what):
        dt = time.perf_counter() - self.t0
        print(f"\n{what}: {self.n} generated cases in {dt:.1f} s; exit codes {self.codes}")
        return dt


def _call(capsys, argv):
    code = main(argv)
    err = capsys.readouterr().err
    assert code in ALLOWED, (argv, code, err)
    assert "Traceback" not in err, (argv, err)
    return code, err


FUZZ = settings(max_examples=CASES, deadline=None, database=None, derandomize=True,
                suppress_health_check=list(HealthCheck))


def test_check_with_generated_overrides(capsys):
    count = Count()

    @FUZZ
    @given(scene=st.sampled_from(SCENES), sets=st.lists(set_strings, min_size=1, max_size=2),
           engine=st.sampled_from([None, "lammps", "numpy"]), as_json=st.booleans())
    def case(scene, sets, engine, as_json):
        argv = ["check", scene] + [a for s in sets for a in ("--set", s)]
        if engine:
            argv += ["--engine", engine]
        if as_json:
            argv.append("--json")
        code, _ = _call(capsys, argv)
        count.add(code)

    case()
    assert count.n >= CASES
    count.report("check --set fuzz")


def test_deck_with_generated_overrides(capsys):
    count = Count()

    @settings(max_examples=max(1, CASES // 4), deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(scene=st.sampled_from(SCENES), sets=st.lists(set_strings, min_size=1, max_size=2))
    def case(scene, sets):
        code, _ = _call(capsys, ["deck", scene] + [a for s in sets for a in ("--set", s)])
        count.add(code)

    case()
    assert count.n >= max(1, CASES // 4)
    count.report("deck --set fuzz")


def test_generated_argument_vectors(capsys, tmp_path, monkeypatch):
    """Whole argv: every subcommand that cannot start a simulation, with random options and
    arguments (paths that do not exist, numbers where words go, unicode, flags doubled)."""
    monkeypatch.chdir(tmp_path)
    count = Count()
    words = st.one_of(st.sampled_from(EXTREME), st.text(max_size=10),
                      st.sampled_from(["--np", "--set", "--engine", "--out", "--json", "-o",
                                       "--frame", "--pixels", "--fringe-constant", "--steps",
                                       "--force", "--resume", "--oversubscribe", "--", "-h"]))
    # (not lmp: a valid --np would start the real binary on random arguments; `lmp --np 0`
    # and `--np 99` are checked in test_lifecycle.py)
    commands = st.sampled_from(["check", "deck", "scenes", "report", "photoelastic", "resume",
                                "nonsense", ""])

    @settings(max_examples=300, deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(command=commands, rest=st.lists(words, max_size=5))
    def case(command, rest):
        argv = ([command] if command else []) + rest
        try:
            code, _ = _call(capsys, argv)
        except SystemExit as exc:          # only -h / --version may exit: with 0
            assert exc.code in (0, None), argv
            capsys.readouterr()
            code = 0
        count.add(code)

    case()
    assert count.n >= 300
    count.report("argv fuzz")

"""The command line, consistent: one spelling per option (the CLI reference page's table, docs/reference/cli.md, is generated
from the parser and must be current), help on every option, ``--force`` only overwrites, one
``--np`` parser, ``--debug`` shows the traceback, and every kind of invalid input exits 2."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from lammpsgran.cli import usage
from lammpsgran.cli.common import ranks
from lammpsgran.cli.main import _exit_status, build_parser
from lammpsgran.errors import InputError

PAGE = Path(__file__).resolve().parents[2] / "docs" / "reference" / "cli.md"
COMMANDS = dict(usage.commands(build_parser()))


def _options(sp):
    """The options ``--help`` shows."""
    return [a for a in sp._actions if a.option_strings and a.help != argparse.SUPPRESS
            and not isinstance(a, argparse._HelpAction)]


def test_cli_page_lists_the_options_as_the_parser_has_them():
    """Regenerate with `python -m lammpsgran.cli.usage --write docs/reference/cli.md`."""
    block = usage.readme_block(PAGE.read_text())
    assert block is not None, f"{PAGE.name} lacks {usage.BEGIN} ... {usage.END}"
    assert block == usage.markdown()


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_argument_has_help(command):
    sp = COMMANDS[command]
    bare = [a.option_strings or a.dest for a in sp._actions
            if not isinstance(a, argparse._HelpAction) and not a.help]
    assert not bare, f"{command}: arguments without help: {bare}"


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_one_spelling_per_option(command):
    """``--out`` everywhere (``deck``'s old ``-o`` / ``--output`` are hidden aliases), and
    ``--force`` is a switch that replaces what ``--out`` holds, never a value."""
    for a in _options(COMMANDS[command]):
        shown = [o for o in a.option_strings if o.startswith("--")]
        assert shown and shown[0] not in ("--output", "--outdir", "--output-dir"), \
            f"{command}: {a.option_strings}: write it --out"
        if "--force" in a.option_strings:
            assert a.nargs == 0 and ("replace" in a.help), f"{command} --force: {a.help}"


def test_np_is_one_parser_with_one_default():
    for command in ("run", "resume", "sweep"):
        (np,) = [a for a in _options(COMMANDS[command]) if "--np" in a.option_strings]
        assert np.type is ranks and np.default == "auto", command
        assert any("--oversubscribe" in a.option_strings for a in _options(COMMANDS[command]))
    for bad in ("0", "-1", "two", "1.5"):
        with pytest.raises(argparse.ArgumentTypeError, match="--np"):
            ranks(bad)


def test_debug_shows_the_traceback_with_the_same_exit_status(cli):
    code, _, err = cli("run", "no-such-scene")
    assert code == 2 and "Traceback" not in err and "no-such-scene" in err
    for args in (("--debug", "run", "no-such-scene"), ("run", "no-such-scene", "--debug")):
        code, _, err = cli(*args)
        assert code == 2 and "Traceback (most recent call last)" in err, args


def test_every_input_error_exits_2():
    """The six kinds of invalid input share one base class, so the command line maps all of
    them, and any new one, to exit status 2."""
    from lammpsgran.analysis import AnalysisInputError
    from lammpsgran.elastic.errors import ElasticInputError
    from lammpsgran.rundir.lifecycle import RunDirError
    from lammpsgran.scene import SceneError
    from lammpsgran.sweep import PointError, SweepError
    from lammpsgran.timestep import NoStableStep
    errors = [SceneError("contact.kn", -1, "must be > 0"), SweepError("--grid", "x", "a list"),
              AnalysisInputError("start", -2.0, "a time >= 0 [s]"),
              RunDirError("--out = 'x': is a file"), NoStableStep("run.integrator", "m", "no dt"),
              ElasticInputError("radius", 0.0, "> 0"),
              PointError("p0", {"contact.kn": -1}, SceneError("contact.kn", -1, "> 0"))]
    for exc in errors:
        assert isinstance(exc, InputError), type(exc)
        assert _exit_status(exc) == 2, type(exc)
    assert str(errors[2]) == "start = -2.0: a time >= 0 [s]" and errors[2].name == "start"


def test_an_engine_that_cannot_take_ranks_is_refused(cli, tmp_path):
    code, _, err = cli("run", "two-disk", "--engine", "numpy", "--np", "2", "--out", tmp_path)
    assert code == 2 and "--np = 2" in err and "--engine lammps" in err


def test_deck_writes_with_out_and_keeps_its_old_alias(cli, tmp_path):
    for flag in ("--out", "-o"):
        deck = tmp_path / flag.strip("-") / "in.lammps"
        code, _, err = cli("deck", "two-disk", flag, deck)
        assert code == 0 and deck.is_file() and (deck.parent / "atoms.data").is_file(), err


def test_stress_load_is_magnitude_not_force(cli, tmp_path):
    png = tmp_path / "s.png"
    code, out, _ = cli("stress", "--magnitude", "50", "--pixels", "40", "--out", png)
    assert code == 0 and png.stat().st_size > 0
    assert cli("stress", "--force", "50", "--out", png)[0] == 2


def test_scenes_json_is_machine_readable(cli):
    import json
    code, out, _ = cli("scenes", "--json")
    assert code == 0 and "two-disk" in json.loads(out)

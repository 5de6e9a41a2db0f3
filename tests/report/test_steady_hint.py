"""The run report's steady-state line for a sheared run that is not steady yet."""

from __future__ import annotations


def test_a_sheared_run_not_steady_is_told_how_long_to_run():
    """The demo's couette (3 s at 2 rad/s: 0.95 turns) is not steady; the report says how
    far the wheel turned and the run length of 3 turns, and how to extend the run."""
    from types import SimpleNamespace

    from lammpsgran.report.run_report import wheel_turns_hint
    def scene(omega):
        return SimpleNamespace(walls=SimpleNamespace(inner_omega=omega))
    run = SimpleNamespace(scene=scene(2.0), simulated_time=3.0)
    hint = wheel_turns_hint(run)
    assert "turned 0.95 times" in hint and "run.duration=9.42" in hint
    assert "lammpsgran resume RUNDIR" in hint
    assert wheel_turns_hint(SimpleNamespace(scene=scene(0.0), simulated_time=3.0)) == ""

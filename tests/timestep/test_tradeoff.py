"""Speed against accuracy: the sweep runs real LAMMPS and the NumPy engine and its error
falls as dt falls while its cost rises."""

from __future__ import annotations

import math

from lammpsgran.timestep.evidence.tradeoff import read_csv
import pytest



@pytest.mark.lammps
def test_tradeoff_cli_writes_csv_and_chart(cli, tmp_path):
    code, out, err = cli("tradeoff", "two-disk", "--laws", "hooke,lennard-jones", "--points", "3",
                         "--out", tmp_path)
    assert code == 0, err
    pts = read_csv(tmp_path / "tradeoff.csv")
    assert (tmp_path / "tradeoff.png").stat().st_size > 10_000
    assert {(p.law, p.engine) for p in pts} == {(l, e) for l in ("hooke", "lennard-jones")
                                                 for e in ("lammps", "numpy")}
    for engine in ("lammps", "numpy"):
        h = sorted((p for p in pts if p.law == "hooke" and p.engine == engine),
                   key=lambda p: p.dt)
        assert h[0].error < h[-1].error            # smaller dt: more accurate ...
        assert h[0].wall_per_sim_s > h[-1].wall_per_sim_s   # ... and dearer
        assert h[0].error < 0.01                   # t_c/200 meets 1%
    # the two engines integrate the same law the same way: the same error
    for a in (p for p in pts if p.engine == "lammps" and p.law == "hooke"):
        b = next(p for p in pts if p.engine == "numpy" and p.law == "hooke" and p.dt == a.dt)
        assert math.isclose(a.error, b.error, rel_tol=1e-6)


def test_tradeoff_rejects_unknown_law(cli, tmp_path):
    code, _, err = cli("tradeoff", "two-disk", "--laws", "hertz", "--out", tmp_path)
    assert code == 2 and "--laws" in err and "hertz" in err and "allowed" in err


def test_the_chart_draws_every_registered_law(tmp_path):
    """One integrator: a colour per law for every registered law, Hertz-Mindlin included
    (the chart had colours for four laws and failed with a KeyError on the fifth)."""
    from lammpsgran.timestep.evidence.tradeoff import LAWS, Point, chart
    pts = [Point(law, engine, dt, dt / 1e-3, 10 * dt, "restitution", 1 / dt, 100.0, "ok")
           for law in LAWS for engine in ("lammps", "numpy") for dt in (1e-5, 1e-4)]
    assert "hertz-mindlin" in LAWS and len({p.law for p in pts}) == len(LAWS)
    path = chart(pts, tmp_path / "tradeoff.png")
    assert path.stat().st_size > 10_000

"""The replica means of ``results-mean.csv`` and how the sweep page lays its points out: pure
functions of table rows (no simulation; the real sweeps are in test_sweep.py)."""

from __future__ import annotations

import math

import pytest

from lammpsgran.analysis.summary import BOOKKEEPING, OBSERVABLES, UNITS, keys, label
from lammpsgran.sweep.means import aggregate, block_error, columns, cost, mean_sem
from lammpsgran.report.sweep_report import key_label, layout, observables


def _row(mu, seed, p, p_err, status="ok", **extra):
    return {"run": f"p_{mu}_{seed}", "contact.mu": mu, "particles.seed": seed,
            "status": status, "wall_time": 2.0, "steps_done": 1000, "dt": 1e-5,
            "pressure": p, "pressure_err": p_err, "packing_fraction": 0.8,
            "packing_fraction_err": 0.0, **extra}


def test_mean_standard_error_and_block_error():
    m, e, n = mean_sem([1.0, 3.0, math.nan])
    assert (m, n) == (2.0, 2) and e == pytest.approx(1.0)      # std sqrt 2 / sqrt 2
    assert math.isnan(mean_sem([4.0])[1]) and math.isnan(mean_sem([])[0])
    assert block_error([0.3, 0.4], 2) == pytest.approx(0.25)    # sqrt(0.09 + 0.16) / 2
    assert math.isnan(block_error([0.3], 2))                    # a replica without one
    assert cost({"wall_time": 2.0, "steps_done": 1000, "dt": 1e-5}) == pytest.approx(200.0)
    assert math.isnan(cost({"wall_time": 2.0, "steps_done": None, "dt": 1e-5}))


def test_replicas_are_averaged_and_failed_runs_left_out():
    rows = [_row(0.1, 1, 1.0, 0.1), _row(0.1, 2, 3.0, 0.1),
            _row(0.5, 1, 5.0, 0.2), _row(0.5, 2, 99.0, 0.2, status="error")]
    means = aggregate(rows, ["contact.mu", "particles.seed"])
    assert [m["contact.mu"] for m in means] == [0.1, 0.5]
    a, b = means
    assert (a["n_runs"], a["n_ok"], b["n_runs"], b["n_ok"]) == (2, 2, 2, 1)
    assert a["pressure"] == 2.0 and a["pressure_sem"] == pytest.approx(1.0)
    assert a["pressure_err"] == pytest.approx(math.hypot(0.1, 0.1) / 2)
    assert b["pressure"] == 5.0 and math.isnan(b["pressure_sem"])   # one ok replica
    assert a["wall_per_sim_s"] == pytest.approx(200.0)
    cols = columns(means, ["contact.mu", "particles.seed"])
    assert cols[:3] == ["contact.mu", "n_runs", "n_ok"] and "particles.seed" not in cols
    assert cols.index("packing_fraction") < cols.index("pressure") < cols.index("wall_time")
    # without a replica key every run is its own point
    solo = aggregate(rows, ["contact.mu"])
    assert len(solo) == 2 and solo[0]["n_runs"] == 2   # the table's seed column is no key


def test_only_varying_observables_are_plotted():
    rows = [_row(0.1, 1, 1.0, 0.1), _row(0.5, 1, 3.0, 0.1)]
    plotted, constant = observables(rows)
    assert plotted == ["pressure"] and constant == ["packing_fraction"]


def test_layout_lines_colour_heat_paired_and_one_point():
    def means(**grid):
        import itertools
        names = list(grid)
        return [dict(zip(names, combo)) for combo in itertools.product(*grid.values())]
    lay = layout(means(**{"contact.mu": [0.1, 0.3, 0.5]}), ["contact.mu"], False)
    assert lay["kind"] == "lines" and lay["x"] == "contact.mu" and lay["colour"] == []
    m2 = means(**{"contact.mu": [0.1, 0.3, 0.5], "contact.kn": [2e3, 4e3]})
    lay = layout(m2, ["contact.mu", "contact.kn"], False)
    assert lay["kind"] == "lines" and lay["colour"] == ["contact.kn"]
    m5 = means(**{"contact.mu": [0.1, 0.2, 0.3, 0.4, 0.5], "contact.kn": [1, 2, 3, 4, 5]})
    lay = layout(m5, ["contact.mu", "contact.kn"], False)
    assert (lay["kind"], lay["x"], lay["y"]) == ("heat", "contact.mu", "contact.kn")
    m4 = means(**{"contact.mu": [0.1, 0.2, 0.3, 0.4, 0.5], "contact.kn": [1, 2, 3, 4]})
    assert layout(m4, ["contact.mu", "contact.kn"], False)["kind"] == "lines"
    paired = [{"contact.mu": 0.1, "contact.kn": 1}, {"contact.mu": 0.3, "contact.kn": 2}]
    lay = layout(paired, ["contact.mu", "contact.kn"], True)
    assert lay["kind"] == "lines" and lay["paired"] == ["contact.kn"]
    one = layout([{"contact.mu": 0.1}], ["contact.mu"], False)
    assert one["kind"] == "none" and one["fixed"] == ["contact.mu"]
    assert layout([{}], [], False)["kind"] == "none"


def test_units_and_meanings_come_from_one_table():
    # every key summarize() returns is in the table, with a unit; analyze prints from it
    for k in keys(annulus=True):
        base = k[:-4] if k.endswith("_err") else k
        assert base in OBSERVABLES or base in BOOKKEEPING, k
        assert UNITS[base]
    assert label("pressure") == "pressure [N/m]" and label("pressure_err") == "pressure_err [N/m]"
    assert label("wheel_torque") == "wheel_torque [N m]" and label("other") == "other"
    assert key_label("contact.kn") == "contact.kn [N/m]"
    assert key_label("contact.mu") == "contact.mu [1]"

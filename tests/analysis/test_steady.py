"""The steady-state criterion on the kinetic energy (lammpsgran.analysis.steady)."""

from __future__ import annotations

import numpy as np

from lammpsgran.analysis.steady import REF_BLOCKS, steady_from_series


def _noise(n, seed=0, scale=0.05):
    return scale * np.random.default_rng(seed).normal(size=n)


def test_a_transient_then_noise_starts_after_the_transient():
    t = np.linspace(0.0, 3.0, 301)
    e = 1.0 + 4.0 * np.exp(-t / 0.1) + _noise(t.size)      # a burst decaying in ~0.5 s
    st = steady_from_series(t, e)
    assert st.reached
    # e - 1 = 4 exp(-t/0.1) is below the blocks' scatter (~0.02) from t ~ 0.5 s
    assert 0.2 < st.t_steady < 0.8, st.t_steady
    assert st.deviating[0] and not st.deviating[-REF_BLOCKS:].any()


def test_stationary_noise_is_steady_from_the_start():
    t = np.linspace(0.0, 3.0, 301)
    st = steady_from_series(t, 1.0 + _noise(t.size, seed=3))
    assert st.reached and st.t_steady <= 0.2


def test_a_steady_drift_never_settles():
    t = np.linspace(0.0, 3.0, 301)
    st = steady_from_series(t, t + _noise(t.size, scale=0.001))
    assert st.drifts and not st.reached
    assert "not steady" in st.describe()


def test_too_few_frames_fall_back_to_half_way():
    t = np.linspace(0.0, 1.0, 10)
    st = steady_from_series(t, np.ones(10))
    assert not st.reached and st.t_steady == 0.5

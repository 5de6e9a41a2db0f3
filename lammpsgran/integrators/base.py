"""What an integrator is: one class holding everything about one time-stepping scheme.

A scheme is written once per concern, all in its own file:

* its **linear stability bound** for the contact ``x'' = -w^2 x - gamma x'``
  (:meth:`Integrator.bound`, ``w`` [rad/s], ``gamma`` [1/s] -> [s]), the formula as text
  (:attr:`Integrator.formula`, the stability study prints it) and the one-step map's spectral
  radius (:meth:`Integrator.amplification`, which the tests check the bound against);
* its **one-dimensional collision step** (:meth:`Integrator.start_1d` /
  :meth:`Integrator.step_1d`, or the whole loop :meth:`Integrator.run_1d`): the scheme applied
  to a vector of independent head-on collisions (onset phases), which ``dt = "auto"``
  (:mod:`lammpsgran.timestep`) integrates to pick a timestep;
* its **NumPy engine step** (:meth:`Integrator.setup`, :meth:`Integrator.step`, and
  :meth:`Integrator.saved` / :meth:`Integrator.restore` for checkpoints).  The engine hands
  the integrator its operations (``ops``: the module
  :mod:`lammpsgran.engines.numpy.integrate`, with ``setup``, ``step``, ``free_slices``,
  ``place_wheel``, ``needs_rebuild``, ``build_neighbors``, ``compute_forces``...), so this
  package imports nothing of the engine and sits in the lowest layer beside the laws;

The registry (:mod:`lammpsgran.integrators`) maps ``run.integrator`` names to these classes;
the scene schema's allowed values, the engines' capabilities (``engine.runs(name)``), the
stability bound and ``dt = "auto"`` all read it.
"""

from __future__ import annotations

import numpy as np


class Integrator:
    """One time-stepping scheme.  Subclasses set :attr:`name` and override :meth:`bound`,
    :meth:`amplification`, :meth:`step_1d` (or :meth:`run_1d`) and :meth:`step`.

    An instance is one run's integrator in the NumPy engine (it may keep per-run state, e.g.
    the midpoint rule's previous level); the physics methods are class methods."""

    #: the ``run.integrator`` value
    name: str = ""
    #: the instant of the velocities a dump shows
    velocities: str = "full step"
    #: the stability bound as text (w^2 = kn/m_eff, gamma = gamma_n), for reports
    formula: str = ""
    #: True for a two-level scheme whose even and odd steps carry two copies of the
    #: velocity (the midpoint rule): the collision model reports both (``e``, ``e_alt``)
    alternates: bool = False

    def __init__(self, ops=None):
        #: the NumPy engine's operations (:mod:`lammpsgran.engines.numpy.integrate`)
        self.ops = ops

    # ------------------------------------------------------------------- stability
    @classmethod
    def bound(cls, w: float, gamma: float = 0.0) -> float:
        """Largest stable step [s] for ``x'' = -w^2 x - gamma x'`` (0: none is stable)."""
        raise NotImplementedError

    @classmethod
    def amplification(cls, w: float, gamma: float, h: float) -> float:
        """Spectral radius of the one-step map for the linear contact (``> 1``: unstable)."""
        raise NotImplementedError

    @classmethod
    def law_bound(cls, law, pair) -> tuple[float, float, float]:
        """``(bound [s], gamma [1/s] it used, reference step [s])`` for ``law`` (as the
        engine integrates it) and a pair of ``m_eff`` [kg].  The reference step is what a
        sweep of dt is relative to when the bound is 0 (no stable step); 0 otherwise."""
        w, g = law.stability_mode(pair)
        return cls.bound(w, g), g, 0.0

    # ----------------------------------------------------- one-dimensional collisions
    @classmethod
    def start_1d(cls, accel, gap, x, u) -> dict:
        """What :meth:`step_1d` carries from step to step (the last acceleration)."""
        return {"a": accel(x, u)}

    @classmethod
    def step_1d(cls, mem: dict, accel, gap, x, u, dt: float, n: int):
        """Step ``n`` (1, 2, ...) of ``x'' = accel(x, u)`` for arrays of independent copies;
        returns the new ``(x, u)`` and updates ``mem``."""
        raise NotImplementedError

    @classmethod
    def run_1d(cls, accel, gap, x, u, dt: float, n_max: int, stop):
        """Integrate ``x'' = accel(x, u)`` for a vector of independent copies (onset phases),
        exactly as the NumPy engine steps a pair.  ``gap(x) > 0`` inside the interaction;
        ``stop(x, u, x_prev, u_prev) -> bool`` ends the loop (checked every step).  Returns
        ``(x, u, x_prev, u_prev, n)``: the last two states and the number of steps taken."""
        mem = cls.start_1d(accel, gap, x, u)
        xp, up = x.copy(), u.copy()
        n = 0
        while n < n_max:
            n += 1
            xp, up = x, u
            x, u = cls.step_1d(mem, accel, gap, x, u, dt, n)
            if stop(x, u, xp, up):
                break
        return x, u, xp, up, n

    # ------------------------------------------------------------- the NumPy engine
    def setup(self, state, model) -> None:
        """The step-0 forces (a run's setup)."""
        self.ops.setup(state, model)

    def step(self, state, model, *, energy: bool = False):
        """Advance ``state`` one step in place; returns it."""
        raise NotImplementedError

    def saved(self) -> dict:
        """The arrays of the integrator's own state a checkpoint holds (none by default)."""
        return {}

    def restore(self, state, data: dict) -> None:
        """Take back what :meth:`saved` returned, on resuming."""


def spectral_radius(m: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(m))))


def two_by_two_radius(trace: float, det: float) -> float:
    """Spectral radius of a 2x2 map from its trace and determinant."""
    return float(np.max(np.abs(np.roots([1.0, -trace, det]))))



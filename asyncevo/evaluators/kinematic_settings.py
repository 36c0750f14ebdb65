"""The kinematic evaluator's own settings, the ``[task.kinematic]`` table: which arithmetic the compiled
kernel uses (:mod:`asyncevo.evaluators.kinematic_jit`), i.e. which version of the model runs.

- ``"numpy"``: numpy's bits (:mod:`asyncevo.evaluators.kinematic_jit_math`): the results of
  ``kinematic.simulate`` (the model's readable numpy definition) bit for bit; every run recorded before
  the setting existed ran with it (``profiles.RECORDED_BEFORE``);
- ``"fast"``: cheap float64 approximations of tanh, sin and cos, each within 3e-10 of the exact
  function (:mod:`asyncevo.evaluators.kinematic_jit_fast`; the footprint's collision test keeps
  numpy's float32 sin/cos in both versions): the same model, ~1e-10 away from the
  ``"numpy"`` arithmetic at every step (itself ~1e-7 away from exact trigonometry: float32), so single
  trajectories part where a contact or a tile boundary amplifies the difference but the distribution
  of results is the same (docs/architecture.md, "The kinematic model").

A module of its own, without numba, so that the config reads and checks it anywhere.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from asyncevo.settings import choice, setting

ARITHMETICS = ("fast", "numpy")
DEFAULT_ARITHMETIC = "fast"


@dataclass(frozen=True)
class KinematicSettings:
    """The arithmetic of every kinematic evaluation."""

    # the progress line's note while no evaluation is back (asyncevo.progress): numba compiles the
    # scalar and the lane kernel once per install and arithmetic (~80 s + ~70 s on a quiet 2-core
    # machine, `asyncevo bench kinematic`'s compile figures) and loads them from its cache after that
    WARM_UP_NOTE: ClassVar[str] = "no evaluation yet: the first run on a machine compiles the kinematic kernel, 2-3 min, cached after"

    arithmetic: str = setting(DEFAULT_ARITHMETIC, choice(*ARITHMETICS),
                              "the kernel's tanh/sin/cos: fast (float64 approximations, within 3e-10) or numpy "
                              "(numpy's bits, identical to kinematic.simulate; runs recorded before this key)")

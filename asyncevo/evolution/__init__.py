"""The evolutionary loop: robots, pools, removal, mating, the N knob (no SimPy inside).

Its names load on first use (:mod:`asyncevo.lazy`): morphological novelty imports the learner's
compiled novelty (numba).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from asyncevo.lazy import lazy_package

if TYPE_CHECKING:
    from asyncevo.evolution.morph_novelty import MorphNovelty
    from asyncevo.evolution.policy import EvolutionPolicy, PoolUpdate
    from asyncevo.evolution.robot import Learned, Robot

lazy_package(__name__, {  # public name -> the module defining it
    "MorphNovelty": "morph_novelty", "EvolutionPolicy": "policy", "PoolUpdate": "policy", "Learned": "robot",
    "Robot": "robot",
})

"""The evolutionary loop: robots, pools, removal, mating, the N knob (no SimPy inside)."""

from asyncevo.evolution.morph_novelty import MorphNovelty
from asyncevo.evolution.policy import EvolutionPolicy, PoolUpdate
from asyncevo.evolution.robot import Learned, Robot

__all__ = ["EvolutionPolicy", "Learned", "MorphNovelty", "PoolUpdate", "Robot"]

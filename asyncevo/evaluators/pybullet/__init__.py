"""The PyBullet evaluator (DIRECT mode): geometry in :mod:`.build`, episodes in :mod:`.evaluator`,
pictures in :mod:`.render`."""

from asyncevo.evaluators.pybullet.evaluator import PhysicsSettings, PyBulletEvaluator, run_episode

__all__ = ["PhysicsSettings", "PyBulletEvaluator", "run_episode"]

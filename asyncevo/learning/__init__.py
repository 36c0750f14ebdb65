"""Controller learning: the NIP-ES learner (ask/tell over single evaluations, pycma inside), generic
k-nearest-neighbour novelty with an archive, and the controller archive.

The learner holds no clock and knows nothing of SimPy: the engine asks it for candidates, evaluates
them whenever its virtual cores allow, and tells it the results in whatever order they complete.
"""

from asyncevo.learning.archive import ArchiveEntry, ControllerArchive, key_of, make_key
from asyncevo.learning.box_transform import BoxTransform
from asyncevo.learning.cma_adapter import CMAAdapter
from asyncevo.learning.config import NIPESConfig
from asyncevo.learning.nipes import Candidate, NIPESLearner, Scored
from asyncevo.learning.novelty import NoveltyArchive, euclidean_matrix, knn_mean, novelty_scores

__all__ = [
    "ArchiveEntry",
    "BoxTransform",
    "CMAAdapter",
    "Candidate",
    "ControllerArchive",
    "NIPESConfig",
    "NIPESLearner",
    "NoveltyArchive",
    "Scored",
    "euclidean_matrix",
    "key_of",
    "knn_mean",
    "make_key",
    "novelty_scores",
]

"""Controller learning: the NIP-ES learner (ask/tell over single evaluations, pycma inside), generic
k-nearest-neighbour novelty with an archive, and the controller archive.

The learner holds no clock and knows nothing of SimPy: the engine asks it for candidates, evaluates
them whenever its virtual cores allow, and tells it the results in whatever order they complete.

Its names load on first use (:mod:`asyncevo.lazy`): pycma, imported by the learner, imports scipy.stats.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from asyncevo.lazy import lazy_package

if TYPE_CHECKING:
    from asyncevo.learning.archive import ArchiveEntry, ControllerArchive, key_of, make_key
    from asyncevo.learning.box_transform import BoxTransform
    from asyncevo.learning.cma_adapter import CMAAdapter
    from asyncevo.learning.config import NIPESConfig
    from asyncevo.learning.nipes import Candidate, NIPESLearner, Scored
    from asyncevo.learning.novelty import NoveltyArchive, euclidean_matrix, knn_mean, novelty_scores

lazy_package(__name__, {  # public name -> the module defining it
    "ArchiveEntry": "archive", "ControllerArchive": "archive", "key_of": "archive", "make_key": "archive",
    "BoxTransform": "box_transform", "CMAAdapter": "cma_adapter", "NIPESConfig": "config",
    "Candidate": "nipes", "NIPESLearner": "nipes", "Scored": "nipes",
    "NoveltyArchive": "novelty", "euclidean_matrix": "novelty", "knn_mean": "novelty", "novelty_scores": "novelty",
})

"""The virtual cluster: the SimPy engine, the ready queue and its dispatch orders, re-timing. The
only package that imports SimPy. Executors (real compute) are :mod:`asyncevo.executors`, cost models
:mod:`asyncevo.costs`.

Its names load on first use (:mod:`asyncevo.lazy`): the driver imports the body decoder (scipy.ndimage),
which a command reading only the dispatch orders should not pay."""

from __future__ import annotations

from typing import TYPE_CHECKING

from asyncevo.lazy import lazy_package

if TYPE_CHECKING:
    from asyncevo.engine.cluster import Job, VirtualCluster
    from asyncevo.engine.driver import Engine, Progress, RunOutcome
    from asyncevo.engine.queue import ReadyQueue

lazy_package(__name__, {  # public name -> the module defining it
    "Job": "cluster", "VirtualCluster": "cluster", "Engine": "driver", "Progress": "driver", "RunOutcome": "driver",
    "ReadyQueue": "queue",
})

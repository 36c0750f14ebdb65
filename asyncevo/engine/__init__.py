"""The virtual cluster: the SimPy engine, the ready queue and its dispatch orders, re-timing. The
only package that imports SimPy. Executors (real compute) are :mod:`asyncevo.executors`, cost models
:mod:`asyncevo.costs`."""

from asyncevo.engine.cluster import Job, VirtualCluster
from asyncevo.engine.driver import Engine, Progress, RunOutcome
from asyncevo.engine.queue import ReadyQueue

__all__ = ["Engine", "Job", "Progress", "ReadyQueue", "RunOutcome", "VirtualCluster"]

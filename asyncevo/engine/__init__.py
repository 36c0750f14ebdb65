"""The virtual cluster: SimPy engine, ready queue and dispatch, cost models, executors."""

from asyncevo.engine.cluster import Job, VirtualCluster
from asyncevo.engine.cost import CostModel, cost_model
from asyncevo.engine.driver import Engine, Progress, RunOutcome
from asyncevo.engine.executors import InlineExecutor, ProcessExecutor, make_executor
from asyncevo.engine.queue import ReadyQueue

__all__ = [
    "CostModel",
    "Engine",
    "InlineExecutor",
    "Job",
    "ProcessExecutor",
    "Progress",
    "ReadyQueue",
    "RunOutcome",
    "VirtualCluster",
    "cost_model",
    "make_executor",
]

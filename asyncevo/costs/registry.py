"""The cost-model registry: ``cost.model`` name -> class (filled by ``@COST_MODELS.register``)."""

from asyncevo.registry import Registry

COST_MODELS = Registry("cost model")

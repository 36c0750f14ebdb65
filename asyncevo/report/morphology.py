"""A robot's morphological value, as the run's ``evolution.morph_extent`` measures it (the definition is
in :mod:`asyncevo.report.metrics`' docstring)."""

from __future__ import annotations

from typing import Any

import polars as pl

from asyncevo.body.descriptor import COUNT_SCALE
from asyncevo.body.geometry import GRID

MORPH_VALUE: pl.Expr = (
    (pl.col("width") + pl.col("depth") + pl.col("height")).cast(pl.Float64) / GRID
    + (pl.col("n_wheels") + pl.col("n_sensors") + pl.col("n_leg_joints") + pl.col("n_casters")).cast(pl.Float64) / COUNT_SCALE
).alias("morph_value")


def with_morph_value(robots: pl.DataFrame, evolution: Any = None) -> pl.DataFrame:
    """``robots`` plus its ``morph_value`` column, measured as the run's ``evolution.morph_extent`` says:
    ``voxels`` from the table's columns (:data:`MORPH_VALUE`); ``connectors`` (the reference's
    descriptor) by re-decoding each genome with the run's ``evolution.body_encoding``."""
    if getattr(evolution, "morph_extent", "voxels") == "voxels" or robots.height == 0:
        return robots.with_columns(MORPH_VALUE)
    from asyncevo.body.descriptor import morph_variance_value
    from asyncevo.body.encoding import plan_from_json

    cache: dict[str, float] = {}
    for text in robots["genome"].unique().to_list():
        cache[text] = morph_variance_value(plan_from_json(text, evolution.body_encoding, getattr(evolution, "cppn_sums", "ordered")), "connectors")
    return robots.with_columns(pl.Series("morph_value", [cache[t] for t in robots["genome"].to_list()], dtype=pl.Float64))


def morph_value(robots: pl.DataFrame) -> pl.Expr:
    """The robots' morphological value: the column :func:`with_morph_value` added, else :data:`MORPH_VALUE`."""
    return pl.col("morph_value") if "morph_value" in robots.columns else MORPH_VALUE

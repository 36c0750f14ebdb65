"""Profiles: named, consistent sets of config values (the top-level key ``profile``).

``paper`` is every default: the algorithm as the paper describes it, and the reference framework
where the paper is silent. ``reference`` is the code as it ran for the paper's results
(AutonomousRoboticEvolution/AREFramework, experiments/mnipes_v2 at 4ef0f145 and the learner at
d91150b4), quirks included; docs/architecture.md ("Where we follow the reference, where we do not")
gives the source of every value. A profile only fills in keys the config leaves out: any key set in
the config (or with ``--set``) wins, and the run's ``config.toml`` records every resolved value, so a
profile never hides one. A new rule joins a profile with one line in :data:`PROFILES`.
"""

from __future__ import annotations

from typing import Any

PROFILES: dict[str, dict[str, Any]] = {
    "paper": {},
    "reference": {
        "evolution.update_sequence": "reference",  # M_NIPES::update / reproduction / init_next_pop
        "evolution.worst_ties": "earliest",  # M_NIPES::remove_worst_gene
        "evolution.distance_first": "other",  # Novelty::distances: dist_fct(pop[i], ind_desc)
        "evolution.cell_order": "x_slowest",  # Novelty::distance_fcts::positional
        "learning.novelty_k_rule": "reference",  # CMAESLearner::iterate's static k
        "learning.novelty_k": 1,  # #kValue in experiments/mnipes_v2/parameters.csv
        "learning.novelty_self": True,  # Novelty::distances: the candidate at distance 0
        "learning.weights_from": "genotype",  # CMAESLearner::update_ctrl: tanh of the raw genotype
        "learning.inputs": "reference",  # M_NIPES::init_new_learner: 2 x sensors + 1 inputs (IR, camera read 0)
        "task.sensor_noise": 0.0,  # #inputNoiseLevel in experiments/mnipes_v2/parameters.csv
        "task.still_step": 0.02,  # M_NIPES::finish_eval runs at every #timeStep (0.02 s) simulation step
        "task.leg_rule": "reference",  # misc::get_next_joint_position (EAFramework/src/misc/utilities.cpp)
        "evolution.body_encoding": "reference",  # NN2CPPNGenome + nn2 cppn.hpp as it ran (crossover returned parent 1)
        "evolution.morph_extent": "connectors",  # Morphology_CPPNMatrix::getRobotDimensions / CartDesc::getCartDesc
    },
}
DEFAULT_PROFILE = "paper"


def _copy(data: dict[str, Any]) -> dict[str, Any]:
    return {k: (_copy(v) if isinstance(v, dict) else v) for k, v in data.items()}


def _table(out: dict[str, Any], path: list[str]) -> dict[str, Any] | None:
    """The table at ``path`` in ``out`` (made when missing); None when a non-table is in the way (the
    config loader reports it)."""
    for part in path:
        out = out.setdefault(part, {})
        if not isinstance(out, dict):
            return None
    return out


def fill_missing(data: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """A copy of the config dict ``data`` with each dotted ``values`` key (``task.sensor_noise``,
    ``cost.body.setup_s``) filled in where ``data`` sets none (tables copied, never modified in place)."""
    out = _copy(data)
    for dotted, value in values.items():
        *path, key = dotted.split(".")
        table = _table(out, path)
        if table is not None:
            table.setdefault(key, value)
    return out


def apply_profile(data: dict[str, Any], name: str) -> dict[str, Any]:
    """A copy of the config dict ``data`` with profile ``name``'s values filled in where ``data`` sets
    none. ``name`` must be a key of :data:`PROFILES`."""
    return fill_missing(data, PROFILES[name])


# Keys whose default changed after run directories were recorded without them: a recorded config.toml
# that lacks one ran with the value here (a new default must never change how an old run resumes,
# replays or verifies). One line per changed default.
RECORDED_BEFORE: dict[str, Any] = {
    "task.noise_stream": "seed_sequence",  # the default became "counter" with issue 23's kernel
    "task.kinematic.arithmetic": "numpy",  # the default became "fast" with issue 23 (kinematic_settings)
    "evolution.cppn_sums": "blas",  # the default became "ordered" with issue 23 (mirror-image organ ties)
}


# The layout before each plug-in's settings had a table of their own (issue 22): [cost] held every cost
# model's keys, prefixed where they would have collided (a run's config.toml carried all 15). Each flat
# key -> where it lives now; a recorded config.toml in that layout reads through current_layout. One
# line per moved key; the section's plug-in key (FLAT_CHOOSERS) says which table was in use.
FLAT_LAYOUT: dict[str, str] = {
    "cost.body_setup_s": "cost.body.setup_s",
    "cost.body_s_per_sim_s": "cost.body.s_per_sim_s",
    "cost.body_s_per_sim_s_per_leg": "cost.body.s_per_sim_s_per_leg",
    "cost.body_s_per_sim_s_per_wheel": "cost.body.s_per_sim_s_per_wheel",
    "cost.body_s_per_sim_s_per_caster": "cost.body.s_per_sim_s_per_caster",
    "cost.body_s_per_sim_s_per_sensor": "cost.body.s_per_sim_s_per_sensor",
    "cost.setup_s": "cost.sim_time.setup_s",
    "cost.s_per_sim_s": "cost.sim_time.s_per_sim_s",
    "cost.mean_s": "cost.lognormal.mean_s",
    "cost.sigma": "cost.lognormal.sigma",
    "cost.duration_s": "cost.fixed.duration_s",
    "cost.trace": "cost.trace.path",
}
FLAT_CHOOSERS = {"cost": ("model", "body")}  # section -> (its plug-in key, that key's default then)


def current_layout(data: dict[str, Any]) -> dict[str, Any]:
    """A copy of a recorded config dict in today's layout: each :data:`FLAT_LAYOUT` key moved into the
    table of its plug-in when that plug-in is the one chosen, and dropped when it is not (a plug-in not
    chosen never read its keys, and today's config.toml does not carry them). A config already in
    today's layout is returned as it is."""
    out = _copy(data)
    for flat, new in FLAT_LAYOUT.items():
        section, key = flat.split(".")
        table = out.get(section)
        if not isinstance(table, dict) or key not in table or isinstance(table[key], dict):
            continue
        value = table.pop(key)
        chooser, default = FLAT_CHOOSERS[section]
        *path, new_key = new.split(".")
        if table.get(chooser, default) == path[1]:
            target = _table(out, path)
            if target is not None:
                target.setdefault(new_key, value)
    return out


def recorded_config(data: dict[str, Any]) -> dict[str, Any]:
    """A run directory's recorded config dict as it ran: in today's layout (:func:`current_layout`),
    with :data:`RECORDED_BEFORE` filled in where it has no value."""
    return fill_missing(current_layout(data), RECORDED_BEFORE)

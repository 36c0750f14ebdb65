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


def fill_missing(data: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """A copy of the config dict ``data`` with each dotted ``values`` key filled in where ``data`` sets
    none (tables copied, never modified in place)."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    for dotted, value in values.items():
        section, key = dotted.split(".")
        table = out.setdefault(section, {})
        if isinstance(table, dict):  # a non-table is reported by the config loader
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
}


def recorded_config(data: dict[str, Any]) -> dict[str, Any]:
    """A run directory's recorded config dict, with :data:`RECORDED_BEFORE` filled in where it has no
    value (what the run ran with)."""
    return fill_missing(data, RECORDED_BEFORE)

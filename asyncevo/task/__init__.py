"""The exploration task: arenas (data, TOML), scoring shared by every evaluator, and how a body-plan
meets the task (controller I/O ordering, organ geometry, sensors)."""

from asyncevo.task.arena import Arena, Obstacle, arena_from_dict, known_arenas, load_arena
from asyncevo.task.robot_io import ControllerLayout, as_plan
from asyncevo.task.scoring import fitness, resample_trajectory, tile_index, visited_matrix

__all__ = [
    "Arena",
    "ControllerLayout",
    "Obstacle",
    "arena_from_dict",
    "as_plan",
    "fitness",
    "known_arenas",
    "load_arena",
    "resample_trajectory",
    "tile_index",
    "visited_matrix",
]

"""bench.twin_courses's stance figures: how many stances measured on one surface the ladders place
on another, and how many the best boundaries for those very stances would (the floor no ladder of
the sensor goes under)."""

from __future__ import annotations

from bench.twin_courses import stance_errors
from scpg.codegen.load import default_robot_path


def test_stance_errors_count_the_ladders_and_the_best_boundaries_misplacements():
    # the hexapod's derived walk ladder: ground >= 548 > synthetic grass >= 472 > sand >= 317
    measured = [
        ("walk", "ground", 600),
        ("walk", "ground", 500),  # reads as synthetic grass
        ("walk", "synthetic_grass", 520),
        ("walk", "synthetic_grass", 560),  # reads as ground
        ("walk", "sand", 400),
        ("walk", "natural_grass", 200),
    ]
    # the best ground | synthetic grass boundary (above 560, at most 600) still misplaces the 500
    assert stance_errors(str(default_robot_path()), measured) == (2, 1)
    assert stance_errors(str(default_robot_path()), measured[:1] + measured[2:3] + measured[4:]) == (0, 0)

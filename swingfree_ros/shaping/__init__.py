"""Shaped reference inputs for swing-free moves (Alici, Kapucu & Baysec 2000, section 3).

No ROS here: the nodes, the CLI, the reports and the tests all call these functions.
"""
from swingfree_ros.shaping.impulse import SHAPERS, shaper
from swingfree_ros.shaping.moves import (
    Limits, METHODS, MoveRejected, MoveSpec, Piece, Plan, PlanParts, natural_frequency,
    plan_move, register_method)
from swingfree_ros.shaping.profiles import PROFILES, Profile
from swingfree_ros.shaping.ramp import ramp_split

__all__ = [
    'Limits', 'METHODS', 'MoveRejected', 'MoveSpec', 'PROFILES', 'Piece', 'Plan',
    'PlanParts', 'Profile', 'SHAPERS', 'natural_frequency', 'plan_move', 'ramp_split',
    'register_method', 'shaper',
]

# registers the time-optimal methods 'fastest' and 'fastest_zvd' in the method table
from swingfree_ros import optimal as _optimal  # noqa: E402,F401

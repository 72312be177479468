"""Shaped reference inputs for swing-free moves (Alici, Kapucu & Baysec 2000, section 3).

No ROS here: the nodes, the CLI, the reports and the tests all call these functions.
The methods a move can be planned with are listed in one place, ``shaping.methods``.
"""
from swingfree_ros.shaping.impulse import SHAPERS, shaper
from swingfree_ros.shaping.methods import (
    METHODS, MoveRejected, Piece, PlanParts, method, select_methods)
from swingfree_ros.shaping.moves import Limits, MoveSpec, Plan, natural_frequency, plan_move
from swingfree_ros.shaping.profiles import PROFILES, Profile
from swingfree_ros.shaping.ramp import ramp_split

__all__ = [
    'Limits', 'METHODS', 'MoveRejected', 'MoveSpec', 'PROFILES', 'Piece', 'Plan',
    'PlanParts', 'Profile', 'SHAPERS', 'method', 'natural_frequency', 'plan_move',
    'ramp_split', 'select_methods', 'shaper',
]

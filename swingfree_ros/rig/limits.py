# Copyright 2026 swingfree_ros developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""What a rig lets the shaping library plan: its hard limits and the limits to plan within.

The stroke is the cylinder's; the speed is bounded by the full-spool speed (valve flow:
at full opening the link cannot go faster, a setpoint that asks for more is not
tracked); the acceleration by the weaker stall force over the moving mass (the most the
supply pressure can push).  :func:`hard_limits` are these bounds (the shaper node
refuses soft limits outside them); :func:`axis_limits` are the limits a planner on this
rig should use, leaving the position loop a margin.  A planner never reads a rig
itself: the user chooses the rig file (``--rig``), and these turn it into ``Limits``.
A limits-only rig file (rig.params.RigLimits) states its hard limits: its speeds are
those at full valve command, so it is planned within the same share of them.
"""
from dataclasses import dataclass

from swingfree_ros.rig.hydraulics import full_spool_speeds
from swingfree_ros.rig.params import RigLimits
from swingfree_ros.shaping import Limits


def full_command_speeds(rig):
    """(extending, retracting) link speed at full valve command (m/s) of either kind of
    rig file."""
    if isinstance(rig, RigLimits):
        return rig.max_velocity_extend_m_s, rig.max_velocity_retract_m_s
    return full_spool_speeds(rig)


def stall_acceleration(rig):
    """The weaker direction's stall force Ps A2 - Pt A1 over the moving mass M + m (m/s^2)."""
    cylinder, supply = rig.cylinder, rig.supply
    force = supply.supply_pressure_pa * cylinder.annulus_area_m2 \
        - supply.tank_pressure_pa * cylinder.piston_area_m2
    return force / (rig.link.mass_kg + rig.pendulum.mass_kg)


def hard_limits(rig):
    """shaping.Limits of the rig: stroke, slower full-spool speed, stall acceleration (a
    limits-only file: its stroke, slower speed and acceleration)."""
    if isinstance(rig, RigLimits):
        return Limits(rig.min_position_m, rig.max_position_m, min(full_command_speeds(rig)),
                      rig.max_acceleration_m_s2)
    return Limits(0.0, rig.cylinder.stroke_m, min(full_spool_speeds(rig)),
                  stall_acceleration(rig))


@dataclass(frozen=True)
class AxisLimits:
    """Direction-dependent limits of the axis; :meth:`for_move` gives shaping Limits."""

    max_velocity_extend: float
    max_velocity_retract: float
    max_acceleration: float
    min_position: float = None
    max_position: float = None

    def for_move(self, distance):
        """Limits for a move of signed ``distance`` (the speed limit of its direction)."""
        speed = self.max_velocity_extend if distance > 0 else self.max_velocity_retract
        return Limits(self.min_position, self.max_position, speed, self.max_acceleration)


def axis_limits(rig, velocity_fraction=0.5):
    """Velocity and acceleration limits to plan within on a rig (RigParams).

    Velocity: ``velocity_fraction`` of the full-spool speeds (valve flow, docs/design.md
    §5, rig.hydraulics.full_spool_speeds); the default half leaves the position loop the
    other half of the valve for corrections (at 0.8 the closed-loop residual of the
    time-optimal move grows from 0.25 % to 1.6 % on the default rig).  Acceleration: the
    stall acceleration times 1 − f²: by the orifice law the valve drop grows as the
    square of the speed, so at f of full speed only (1 − f²) of the pressure is left to
    accelerate.  Position: the stroke.  A limits-only file (no orifice law to go by): the
    same share of its speeds, its acceleration and its stroke ends as they are.
    """
    if not 0.0 < velocity_fraction < 1.0:
        raise ValueError(f'velocity_fraction must be in (0, 1), got {velocity_fraction}')
    extend, retract = full_command_speeds(rig)
    if isinstance(rig, RigLimits):
        return AxisLimits(velocity_fraction * extend, velocity_fraction * retract,
                          rig.max_acceleration_m_s2, rig.min_position_m, rig.max_position_m)
    return AxisLimits(velocity_fraction * extend, velocity_fraction * retract,
                      (1.0 - velocity_fraction ** 2) * stall_acceleration(rig), 0.0,
                      rig.cylinder.stroke_m)

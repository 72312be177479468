"""What the axis can physically do: the hard limits no soft limit may exceed (no rclpy).

The stroke is the cylinder's; the speed is the full-spool speed of the slower
direction (valve flow: at full opening the link cannot go faster, a setpoint that
asks for more is not tracked); the acceleration is the weaker stall force over the
moving mass (the most the supply pressure can push).  The shaper node refuses soft
limits outside these.
"""
from swingfree_ros.rig.hydraulics import full_spool_speeds
from swingfree_ros.shaping import Limits


def stall_acceleration(rig):
    """The weaker direction's stall force Ps A2 - Pt A1 over the moving mass M + m (m/s^2)."""
    cylinder, supply = rig.cylinder, rig.supply
    force = supply.supply_pressure_pa * cylinder.annulus_area_m2 \
        - supply.tank_pressure_pa * cylinder.piston_area_m2
    return force / (rig.link.mass_kg + rig.pendulum.mass_kg)


def hard_limits(rig):
    """shaping.Limits of the rig: stroke, slower full-spool speed, stall acceleration."""
    return Limits(0.0, rig.cylinder.stroke_m, min(full_spool_speeds(rig)),
                  stall_acceleration(rig))

"""The simulated rig: parameters, hydraulic axis variants, potentiometers (no rclpy)."""
from swingfree_ros.rig.hydraulics import AxisState, make_axis, MODELS
from swingfree_ros.rig.limits import axis_limits, AxisLimits
from swingfree_ros.rig.params import RigParameterError, RigParams
from swingfree_ros.rig.sensors import Potentiometers

__all__ = ['axis_limits', 'AxisLimits', 'AxisState', 'make_axis', 'MODELS', 'Potentiometers',
           'RigParameterError', 'RigParams']

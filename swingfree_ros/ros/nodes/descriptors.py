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

"""The schema tables of swingfree_ros.ros.nodes.parameters declared on rclpy nodes: their
descriptors, the declarations, and the check of a parameter change."""
import sys

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, \
    SetParametersResult

from swingfree_ros.foundation.params import ParameterError

#: an unbounded end of a declared range: rclpy accepts a value equal to a range end, so an
#: infinite end would let inf through; the largest finite numbers do not.
_FLOAT_END = sys.float_info.max
_INT_END = 2 ** 63 - 1


def parameter_descriptor(param) -> ParameterDescriptor:
    """The rclpy descriptor of a schema parameter (swingfree_ros.foundation.params.Param).

    Numeric ranges become FloatingPointRange/IntegerRange (rclpy enforces them, open
    ends included as closed: :func:`check_parameters` refuses the end itself); choices
    are listed in the description and ``additional_constraints``.
    """
    description = param.description + (f' [{param.unit}]' if param.unit else '')
    if param.choices:
        description += f' One of: {", ".join(param.choices)}.'
    descriptor = ParameterDescriptor(description=description, read_only=param.read_only,
                                     additional_constraints=', '.join(param.choices or ()))
    low, high = (None if isinstance(b, str) else b for b in (param.low, param.high))
    if param.type is float:
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=-_FLOAT_END if low is None else float(low),
            to_value=_FLOAT_END if high is None else float(high), step=0.0)]
    elif param.type is int:
        descriptor.integer_range = [IntegerRange(
            from_value=-_INT_END if low is None else int(low),
            to_value=_INT_END if high is None else int(high), step=1)]
    return descriptor


def declare_parameters(node, table, defaults=None, only=None):
    """Declare the parameters of ``table`` on ``node`` with their descriptors.

    ``defaults`` ({name: value}) replace the table's defaults where the node knows
    better (e.g. gains computed from the rig file it loaded); ``only`` (names) declares
    just those, in the table's order (a node that needs one parameter before the rest).
    """
    values = {**table.defaults(), **(defaults or {})}
    chosen = table.names if only is None else [name for name in table.names if name in only]
    node.declare_parameters('', [(name, values[name], parameter_descriptor(table[name]))
                                 for name in chosen])


def check_parameters(table, parameters) -> SetParametersResult:
    """An on-set-parameters callback's answer: the schema's check of every parameter of
    ``table`` among ``parameters`` (others, e.g. use_sim_time, are left to rclpy)."""
    for parameter in parameters:
        if parameter.name in table:
            try:
                table[parameter.name].check(parameter.value)
            except ParameterError as error:
                return SetParametersResult(successful=False, reason=str(error))
    return SetParametersResult(successful=True)

"""controller_node against axis_sim_node, separate processes over DDS: holding a setpoint,
enable/disable, gain validation, and the watchdog when the sim stops."""
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from swingfree_ros.nodes.common import ERROR, SERVICE_ENABLE, STREAM_QOS, TOPIC_COMMANDS, \
    TOPIC_SETPOINT, TOPIC_TRUE_STATE
from swingfree_ros.process_group import default_params_file, GRAPH_NODES

NODES = {n.name: n for n in GRAPH_NODES}
RATE = 250.0
TARGET = 0.20


def _call(probe, client, request, timeout_s=10.0):
    assert client.wait_for_service(timeout_sec=timeout_s)
    future = client.call_async(request)
    assert probe.spin_until(future.done, timeout_s)
    return future.result()


def _set_double(probe, name, value):
    client = probe.node.create_client(SetParameters, '/controller_node/set_parameters')
    request = SetParameters.Request(parameters=[ParameterMsg(
        name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))])
    return _call(probe, client, request).results[0]


def test_holds_setpoint_ramps_on_enable_and_centres_valve_on_watchdog(process_group, probe):
    sim = process_group.start_node(NODES['axis_sim_node'], default_params_file(),
                                   {'servo_rate_hz': RATE})
    process_group.start_node(NODES['controller_node'], default_params_file(),
                             {'servo_rate_hz': RATE, 'watchdog_timeout_s': 0.1})
    truth = probe.collect(JointState, TOPIC_TRUE_STATE)
    commands = probe.collect(Float64MultiArray, TOPIC_COMMANDS)
    probe.watch_diagnostics()
    setpoint = probe.node.create_publisher(JointTrajectory, TOPIC_SETPOINT, STREAM_QOS)

    def publish_setpoint():
        point = JointTrajectoryPoint(positions=[TARGET], velocities=[0.0], accelerations=[0.0])
        setpoint.publish(JointTrajectory(joint_names=['link'], points=[point]))
    probe.node.create_timer(0.02, publish_setpoint)

    def near_target():
        return truth and abs(truth[-1].position[0] - TARGET) < 1e-3
    assert probe.spin_until(near_target, 30.0), (process_group.log_text('controller_node'),
                                                 truth[-1].position[0] if truth else None)
    probe.spin_for(0.5)
    assert near_target()

    # Disabling ramps the command to exactly 0 (enable_ramp_s 0.2 s), enabling brings it back.
    enable = probe.node.create_client(SetBool, SERVICE_ENABLE)
    reply = _call(probe, enable, SetBool.Request(data=False))
    assert reply.success and 'disabled' in reply.message
    assert probe.spin_until(lambda: commands[-1].data[0] == 0.0, 5.0)
    assert _call(probe, enable, SetBool.Request(data=True)).success
    assert probe.spin_until(lambda: '/controller_node' in probe.diagnostics
                            and probe.diagnostics['/controller_node'][2]['enabled'], 5.0)

    # Gains are validated: an out-of-range value is refused, a valid one is applied.
    assert not _set_double(probe, 'kp_per_m', -1.0).successful
    assert _set_double(probe, 'kp_per_m', 30.0).successful
    assert probe.spin_until(
        lambda: probe.diagnostics['/controller_node'][2]['gain_kp_per_m'] == 30.0, 5.0)

    # Stopping the sim: no more measurements, the watchdog centres the valve.
    assert process_group.stop_child(sim) == 0
    assert probe.spin_until(lambda: probe.diagnostics['/controller_node'][2]['watchdog_active'],
                            10.0)
    count = len(commands)
    assert probe.spin_until(lambda: len(commands) > count + 10, 5.0)
    assert all(c.data[0] == 0.0 for c in commands[count:])
    level, message, values = probe.diagnostics['/controller_node']
    assert level == ERROR and 'watchdog' in message and 'valve centred' in message
    # >= 1: on a loaded machine a loop gap of the sim can trip it briefly before the stop.
    assert values['watchdog_trips'] >= 1 and values['command'] == 0.0
    assert 'watchdog: no measurement' in process_group.log_text('controller_node')

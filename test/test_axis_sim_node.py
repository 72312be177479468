"""axis_sim_node as a separate process over DDS: topics, open-loop response, parameters,
shutdown."""
import math
import signal

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from swingfree_ros.nodes.common import OK, TOPIC_COMMANDS, WARN, TOPIC_JOINT_STATES, \
    TOPIC_TRUE_STATE, STREAM_QOS
from swingfree_ros.process_group import default_params_file, GRAPH_NODES

SIM = [n for n in GRAPH_NODES if n.name == 'axis_sim_node'][0]
RATE = 200.0  # keeps the test light while other tests share the CPUs


def _start(group, name=None, **overrides):
    return group.start_node(SIM, default_params_file(), {'servo_rate_hz': RATE, **overrides},
                            name=name)


def test_publishes_pots_and_truth_and_follows_a_held_spool_command(process_group, probe):
    _start(process_group)
    measured = probe.collect(JointState, TOPIC_JOINT_STATES)
    truth = probe.collect(JointState, TOPIC_TRUE_STATE)
    probe.watch_diagnostics()
    assert probe.spin_until(lambda: len(measured) > 20 and len(truth) > 20, 30.0), \
        process_group.log_text('axis_sim_node')
    assert list(measured[-1].name) == ['link', 'swing']
    assert list(truth[-1].name) == ['link', 'swing', 'spool', 'pressure_a', 'pressure_b']
    # At rest the holding spool keeps the link at its start position (0.15 m).
    assert abs(measured[-1].position[0] - 0.15) < 1e-3
    assert abs(truth[-1].position[0] - 0.15) < 1e-4
    # The chamber pressures balance (P1 A1 = P2 A2, docs/design.md §4: about 26.5 / 43.5 bar).
    p1, p2 = truth[-1].position[3:5]
    assert 20e5 < p1 < p2 < 50e5
    assert abs(truth[-1].effort[0]) < 0.01 * p1 * 8.04e-4

    publisher = probe.node.create_publisher(Float64MultiArray, TOPIC_COMMANDS, STREAM_QOS)
    probe.node.create_timer(0.01, lambda: publisher.publish(Float64MultiArray(data=[0.2])))
    start = truth[-1].position[0]
    assert probe.spin_until(lambda: truth[-1].position[0] > start + 0.02, 20.0)
    last = truth[-1]
    assert last.velocity[0] > 0.0
    assert abs(last.position[2] - 0.2) < 0.02          # spool follows the command
    assert probe.spin_until(lambda: '/axis_sim_node' in probe.diagnostics
                            and probe.diagnostics['/axis_sim_node'][2]['commands_received'] > 0,
                            10.0)
    level, message, values = probe.diagnostics['/axis_sim_node']
    # OK, or WARN only because a loaded machine made the loop miss periods.
    assert level == OK or (level == WARN and 'loop gaps' in message), message
    assert values['spool_command'] == 0.2 and values['nominal_rate_hz'] == RATE
    assert values['model'] == 'full' and values['at_end_stop'] is False


def test_pendulum_override_changes_the_true_natural_frequency(process_group, probe):
    _start(process_group, pendulum_period_s=1.6, pendulum_mass_kg=3.0, model='quasi_static')
    probe.watch_diagnostics()
    assert probe.spin_until(lambda: '/axis_sim_node' in probe.diagnostics, 30.0), \
        process_group.log_text('axis_sim_node')
    values = probe.diagnostics['/axis_sim_node'][2]
    assert math.isclose(values['omega_n_rad_s'], 2.0 * math.pi / 1.6, rel_tol=1e-4)
    assert values['model'] == 'quasi_static'
    process_group.stop()
    # IG = 0: a point mass at r = 0.4 m, omega_n = sqrt(g / r) (paper eq. 5).
    _start(process_group, name='point_mass', pendulum_inertia_cg_kg_m2=0.0)
    probe.diagnostics.clear()
    assert probe.spin_until(lambda: '/axis_sim_node' in probe.diagnostics, 30.0), \
        process_group.log_text('point_mass')
    omega = probe.diagnostics['/axis_sim_node'][2]['omega_n_rad_s']
    assert math.isclose(omega, math.sqrt(9.81 / 0.40), rel_tol=1e-4)


def test_bad_parameters_are_refused_with_the_reason(process_group):
    bad_model = _start(process_group, model='bogus')
    assert bad_model.process.wait(timeout=30) == 2
    log = process_group.log_text('axis_sim_node')
    assert 'model must be one of full, linear, quasi_static' in log
    assert 'Traceback' not in log
    bad_rate = _start(process_group, name='too_fast', servo_rate_hz=5000.0)
    assert bad_rate.process.wait(timeout=30) == 2
    assert 'servo_rate_hz' in process_group.log_text('too_fast')
    too_short = _start(process_group, name='too_short', pendulum_period_s=0.5)
    assert too_short.process.wait(timeout=30) == 2
    assert 'shorter than the point-mass limit' in process_group.log_text('too_short')


def test_sigterm_and_sigint_stop_cleanly(process_group, probe):
    child = _start(process_group)
    measured = probe.collect(JointState, TOPIC_JOINT_STATES)
    assert probe.spin_until(lambda: measured, 30.0)
    child.process.send_signal(signal.SIGTERM)
    assert child.process.wait(timeout=10) == 0
    again = process_group.start('second', child.argv)
    assert probe.spin_until(lambda: 'axis model' in process_group.log_text('second'), 30.0)
    again.process.send_signal(signal.SIGINT)
    assert again.process.wait(timeout=10) == 0
    for name in ('axis_sim_node', 'second'):
        assert 'Traceback' not in process_group.log_text(name)
        assert 'Exception' not in process_group.log_text(name)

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

"""Node faults on the live graph: a node killed or restarted, and what it ends in.

Each scenario runs on a graph of shaper, controller and simulated axis started with
swingfree_ros.ros.process_group (``group``) and a ShaperClient recording :data:`RECORD`
(``client``, after ``wait_for_graph``); it makes the fault, waits for the graph to
settle and returns its figures measured on the recorded topics.  The fault tests
assert on them and `swingfree bench --only faults` prints them.

- :func:`kill_controller_mid_move`: SIGKILL of the controller during a move; the
  simulated axis's fail-safe valve stops the link, the shaper's tracking fault
  abandons the move; then the controller is started again with the same command line.
- :func:`restart_axis`: the simulated axis killed while the shaper holds a position,
  a new one started at another position.
- :func:`restart_shaper`: the shaper killed while holding, started again.
- :func:`freeze_axis_mid_move`: a silent sensor: the simulated axis stopped (SIGSTOP)
  for a second during a move, then continued.

Swing figures come from the simulated axis's ground truth (~/true_state): the
swing's amplitude from its state (metrics.state_amplitude, the median over
:data:`SWING_WINDOW_S` before and after; unlike a fit of the potentiometer signal it
needs no gap-free period, and a busy machine leaves gaps), and the swing the link's
own motion over the restart excites (metrics.excited_swing), which also catches a
motion in quadrature with a swing, which hardly changes its amplitude.  Times are the
client's clock, which the simulated axis's stamps follow (model time on the wall
clock; a model paused behind real time shows in ``model_paused_s``).
"""
import math
import os
import signal
import time

import numpy as np

from swingfree_ros.ros import environment as ros_env
from swingfree_ros.estimation.metrics import excited_swing, state_amplitude
from swingfree_ros.ros.launcher import write_overrides
from swingfree_ros.ros.nodes.parameter_file import check_params_file

#: what the scenarios record (each servo-rate topic costs the recording process CPU).
RECORD = ('true_state', 'setpoint', 'valve_command')
#: the free swing is fitted over two swing periods of the rig (1.4 s).
SWING_WINDOW_S = 2.8
#: the link is taken as stopped this long after a kill before the swing window starts.
REST_S = 0.5
#: after a restarted node reports it is running, this long before the swing window.
SETTLE_S = 0.5
#: the spool counts as at its fail-safe position within this (fraction of full stroke).
SPOOL_TOLERANCE = 0.002
#: the link counts as at rest once it stays this close to where it ends up (m).
REST_BAND_M = 5e-4
#: a fault meant for a point of a move is not made when the client sees it this late (s).
LATE_S = 0.2
#: a restarted node is given this long to come up, and a first plan this long (a busy
#: machine starts Python slowly, and a planning worker's first job builds its caches).
START_TIMEOUT_S = 90.0
#: a restarted controller that hears no measurement this long is started once more
DEAF_RESTART_S = 20.0
DEAF_STARTS = 2
_RESTART = '.restart'


def restart(group, name, overrides=None):
    """Start the node of child ``name`` again with its command line (``overrides``
    {parameter: value} win), as a child named ``<node>.restart<n>``; returns it.

    The new node talks UDP only (ros_env.without_shared_memory): the killed one's
    shared-memory port may be left unusable."""
    node = name.split(_RESTART)[0]
    count = sum(1 for child in group.children if child.name.split(_RESTART)[0] == node)
    new_name = f'{node}{_RESTART}{count}'
    argv = list(group.child(name).argv)
    if overrides:
        path = check_params_file(write_overrides(group.log_dir / f'{new_name}.overrides.yaml',
                                                 node, overrides))
        argv += ['--params-file', str(path)]
    return group.start(new_name, argv, env=ros_env.without_shared_memory(group.env))


def kill(child):
    """SIGKILL a child of the group (a crash: no clean-up); waits until it is gone."""
    os.kill(child.pid, signal.SIGKILL)
    child.process.wait(timeout=10.0)


def kill_controller_mid_move(group, client, controller='controller_node', method='zv',
                             distance=0.3, duration_s=1.8, period_s=1.4, kill_at=0.3):
    """Kill the controller ``kill_at`` of the way through a move of ``distance`` m from the
    held position (by default where a ZV move is fastest), let the fail-safe stop the
    link, then start the controller again.

    Returns the figures (m, s, deg): ``failsafe_s`` from the kill to the spool at the
    fail-safe position, ``stop_distance_m`` the farthest the link got from where it was
    at the kill (until the restart), ``time_to_rest_s``, ``stroke_margin_m`` (closest
    approach to an end stop), the swing before the restart and after it settled and
    ``restart_excited_deg``, ``restart_jump_m`` (how far the link moved from the restart
    on), what the shaper and the axis report, and ``controller`` (the new child's name).
    """
    faults = client.shaper_state().get('faults', 0)
    move = _recorded_move(client, method, distance, duration_s, period_s)
    _wait_for_progress(client, move, kill_at)
    t_kill = client.now()
    kill(group.child(controller))
    client.wait_for(lambda: client.shaper_state().get('faults', 0) > faults, 10.0,
                    'the shaper abandoning the move')
    axis = _fresh_status(client, client.axis, time.monotonic(),
                         lambda s: s.get('failsafe_active') is True, 'the fail-safe')
    shaper = client.shaper_state()
    _sleep_until(client, t_kill + REST_S + SWING_WINDOW_S)
    t_restart = client.now()
    restarted, starts = _hearing_controller(group, client, controller)
    _, t_settled, recording = _running_again(client, t_restart, 'valve_command')
    truth = recording['true_state']
    link_at_kill = float(np.interp(t_kill, truth['t'], truth['link']))
    stopped = (truth['t'] >= t_kill) & (truth['t'] <= t_restart)
    rest = float(np.interp(t_restart, truth['t'], truth['link']))
    omega = axis['omega_n_rad_s']
    before = _swing_deg(truth, t_kill + REST_S, t_restart, omega)
    after = _swing_deg(truth, t_settled, t_settled + SWING_WINDOW_S, omega)
    restart_window = truth['t'] >= t_restart
    return {
        'method': method, 'distance_m': float(distance), 'kill_at': float(kill_at),
        'link_at_kill_m': link_at_kill,
        'speed_at_kill_m_s': float(abs(np.interp(t_kill, truth['t'],
                                                 truth['link_velocity']))),
        'failsafe_position': axis['spool_command'],
        'failsafe_s': _settled_time(truth['t'], stopped, np.abs(
            truth['spool'] - axis['spool_command']) > SPOOL_TOLERANCE) - t_kill,
        'stop_distance_m': float(np.max(np.abs(truth['link'][stopped] - link_at_kill))),
        'time_to_rest_s': _settled_time(truth['t'], stopped,
                                        np.abs(truth['link'] - rest) > REST_BAND_M) - t_kill,
        'rest_position_m': rest,
        'stroke_margin_m': _stroke_margin(truth['link'], client),
        'failsafe_engagements': axis['failsafe_engagements'],
        'axis_message': axis['message'],
        'shaper_state': shaper.get('state'), 'shaper_fault': shaper.get('last_fault'),
        'held_position_m': shaper.get('held_position_m'),
        'swing_before_deg': before, 'swing_after_deg': after,
        'swing_change_deg': after - before,
        'restart_excited_deg': _excited_deg(truth, t_restart, t_settled + SWING_WINDOW_S,
                                            omega),
        'restart_jump_m': float(np.max(np.abs(
            truth['link'][restart_window] - truth['link'][restart_window][0]))),
        'model_paused_s': client.node_status(client.axis).get('dropped_time_s', 0.0),
        'controller': restarted.name, 'controller_starts': starts,
    }


def restart_axis(group, client, axis='axis_sim_node', new_position_m=0.15):
    """Kill the simulated axis while the shaper holds a position; start a new one with
    the link at ``new_position_m`` (a rig that came back somewhere else).

    Returns the figures: ``held_before_m``/``held_after_m`` (the shaper's hold), what the
    shaper reports while the axis is gone (``waiting_fault``), ``stream_gap_s`` (the
    setpoint stream's pause), ``first_setpoint_m`` after it and ``setpoint_offset_m``
    (the largest distance of a setpoint from the new link from then on),
    ``link_motion_m`` (how far the new link moved from where it started), the swing of
    the new axis's load, which starts at rest (``swing_peak_deg``, and ``swing_deg``
    after settling), and ``axis`` (the new child's name).
    """
    held_before = client.shaper_state().get('held_position_m')
    client.start_recording()
    t_kill = client.now()
    kill(group.child(axis))
    client.wait_for(lambda: client.shaper_state().get('state') == 'waiting', 10.0,
                    'the shaper waiting for measurements')
    waiting = client.shaper_state()
    t_restart = client.now()
    restarted = restart(group, axis, {'initial_position_m': float(new_position_m)})
    shaper, t_settled, recording = _running_again(client, t_restart, 'true_state')
    truth, setpoint = recording['true_state'], recording['setpoint']
    new = truth['t'] >= t_restart
    after_kill = np.flatnonzero(setpoint['t'] >= t_kill)
    pause = int(np.argmax(np.diff(setpoint['t'][after_kill])))
    resumed = after_kill[pause + 1:]
    link_then = np.interp(setpoint['t'][resumed], truth['t'][new], truth['link'][new])
    omega = client.node_status(client.axis)['omega_n_rad_s']
    return {
        'held_before_m': held_before, 'new_position_m': float(new_position_m),
        'waiting_fault': waiting.get('last_fault'),
        'stream_gap_s': float(np.diff(setpoint['t'][after_kill])[pause]),
        'shaper_state': shaper.get('state'), 'held_after_m': shaper.get('held_position_m'),
        'first_setpoint_m': float(setpoint['position'][resumed[0]]),
        'setpoint_offset_m': float(np.max(np.abs(setpoint['position'][resumed] - link_then))),
        'link_motion_m': float(np.max(np.abs(truth['link'][new] - new_position_m))),
        'swing_peak_deg': math.degrees(float(np.max(np.abs(truth['swing'][new])))),
        'swing_deg': _swing_deg(truth, t_settled, t_settled + SWING_WINDOW_S, omega),
        'axis': restarted.name,
    }


def restart_shaper(group, client, shaper='shaper_node'):
    """Kill the shaper while it holds a position on a live rig, start it again.

    Returns the figures: ``held_before_m``/``held_after_m`` (the old and the new shaper's
    hold), ``first_setpoint_m`` of the new shaper and its distance from the measured
    link (``first_setpoint_offset_m``), ``setpoint_offset_m`` (the largest from then on),
    ``link_motion_m`` (the link's largest distance from where it was at the kill), the
    swing's amplitude before the kill and after settling (deg), ``restart_excited_deg``,
    and ``shaper`` (the new child's name).
    """
    held_before = client.shaper_state().get('held_position_m')
    client.start_recording()
    _sleep_until(client, client.now() + SWING_WINDOW_S)
    t_kill = client.now()
    kill(group.child(shaper))
    t_restart = client.now()
    restarted = restart(group, shaper)
    state, t_settled, recording = _running_again(client, t_restart, 'setpoint')
    truth, setpoint = recording['true_state'], recording['setpoint']
    streamed = setpoint['t'] >= t_restart
    link_then = np.interp(setpoint['t'][streamed], truth['t'], truth['link'])
    link_at_kill = float(np.interp(t_kill, truth['t'], truth['link']))
    omega = client.node_status(client.axis)['omega_n_rad_s']
    before = _swing_deg(truth, t_kill - SWING_WINDOW_S, t_kill, omega)
    after = _swing_deg(truth, t_settled, t_settled + SWING_WINDOW_S, omega)
    return {
        'held_before_m': held_before, 'held_after_m': state.get('held_position_m'),
        'first_setpoint_m': float(setpoint['position'][streamed][0]),
        'first_setpoint_offset_m': float(abs(setpoint['position'][streamed][0]
                                             - link_then[0])),
        'setpoint_offset_m': float(np.max(np.abs(setpoint['position'][streamed] - link_then))),
        'link_motion_m': float(np.max(np.abs(truth['link'][truth['t'] >= t_kill]
                                             - link_at_kill))),
        'swing_before_deg': before, 'swing_after_deg': after,
        'swing_change_deg': after - before,
        'restart_excited_deg': _excited_deg(truth, t_kill, t_settled + SWING_WINDOW_S, omega),
        'shaper': restarted.name,
    }


def freeze_axis_mid_move(group, client, axis='axis_sim_node', method='zv', distance=0.3,
                         duration_s=1.8, period_s=1.4, stop_at=0.3, frozen_s=1.0):
    """A silent sensor: SIGSTOP the simulated axis ``stop_at`` of the way through a move,
    SIGCONT it ``frozen_s`` later (its model pauses with it: the link is where it was).

    Returns the figures: ``watchdog_after_s`` (from the stop to the controller's first
    command 0), ``commands_while_silent`` and ``largest_command_while_silent`` (from then
    until SIGCONT), ``stream_paused_after_s`` (from the stop to the shaper's last setpoint
    before its stream pauses) and ``stream_resumed_after_s`` (from SIGCONT to its first
    setpoint after), the shaper's state and ``shaper_fault``, ``held_position_m``,
    ``resumed_setpoint_m`` and its distance from the link then (``resumed_offset_m``),
    ``setpoint_spread_m`` (how far the setpoints moved from then on), ``stop_distance_m``
    (how far the link went from where it was frozen), ``rest_position_m`` and
    ``watchdog_trips`` (new ones).
    """
    faults = client.shaper_state().get('faults', 0)
    trips = client.health()['watchdog_trips']
    move = _recorded_move(client, method, distance, duration_s, period_s)
    _wait_for_progress(client, move, stop_at)
    child = group.child(axis)
    t_stop = client.now()
    os.kill(child.pid, signal.SIGSTOP)
    try:
        _sleep_until(client, t_stop + frozen_s)
    finally:
        t_cont = client.now()       # before SIGCONT: the axis may run before this process
        os.kill(child.pid, signal.SIGCONT)
    client.wait_for(lambda: client.shaper_state().get('faults', 0) > faults
                    and client.shaper_state().get('state') == 'idle', 10.0,
                    'the shaper holding again')
    shaper = client.shaper_state()
    _fresh_status(client, client.controller, time.monotonic(), _tracking,
                  'the controller tracking again')
    _sleep_until(client, client.now() + SETTLE_S + REST_S)
    recording = client.take_recording()
    truth, setpoint, commands = (recording[topic] for topic in
                                 ('true_state', 'setpoint', 'valve_command'))
    frozen_at = float(np.interp(t_stop, truth['t'], truth['link']))
    zero = np.flatnonzero((commands['t'] >= t_stop) & (commands['u'] == 0.0))[0]
    silent = (commands['t'] >= commands['t'][zero]) & (commands['t'] < t_cont)
    after_stop = np.flatnonzero(setpoint['t'] >= t_stop)
    pause = int(np.argmax(np.diff(setpoint['t'][after_stop])))
    resumed = after_stop[pause + 1:]
    back = truth['t'] >= t_cont
    return {
        'frozen_s': t_cont - t_stop, 'link_at_stop_m': frozen_at,
        'watchdog_after_s': float(commands['t'][zero] - t_stop),
        'commands_while_silent': int(np.count_nonzero(silent)),
        'largest_command_while_silent': float(np.max(np.abs(commands['u'][silent]))),
        'stream_paused_after_s': float(setpoint['t'][after_stop[pause]] - t_stop),
        'stream_resumed_after_s': float(setpoint['t'][resumed[0]] - t_cont),
        'shaper_state': shaper.get('state'), 'shaper_fault': shaper.get('last_fault'),
        'held_position_m': shaper.get('held_position_m'),
        'resumed_setpoint_m': float(setpoint['position'][resumed[0]]),
        'resumed_offset_m': float(abs(setpoint['position'][resumed[0]] - np.interp(
            setpoint['t'][resumed[0]], truth['t'][back], truth['link'][back]))),
        'setpoint_spread_m': float(np.ptp(setpoint['position'][resumed])),
        'stop_distance_m': float(np.max(np.abs(truth['link'][truth['t'] >= t_stop]
                                               - frozen_at))),
        'rest_position_m': float(truth['link'][-1]),
        'watchdog_trips': client.health()['watchdog_trips'] - trips,
    }


def _hearing_controller(group, client, controller):
    """Start the killed controller again until it hears measurements (at most
    DEAF_STARTS starts); returns (the child, the starts it took).

    A participant started seconds after a SIGKILL of its predecessor has been seen to
    come up deaf to the surviving writers for good (twice in full test runs, once with
    shared memory and once over UDP only; the simulated axis then stalled for 2 s at a
    time); the scenario is about the fail-safe and a bumpless restart, so a deaf start
    is stopped, counted (``controller_starts``) and another one made."""
    for start in range(1, DEAF_STARTS + 1):
        child = restart(group, controller)
        since = time.monotonic()
        try:
            _fresh_status(client, client.controller, since,
                          lambda s: s.get('watchdog_active') is False,
                          'the restarted controller hearing measurements', DEAF_RESTART_S)
            return child, start
        except TimeoutError:
            if start == DEAF_STARTS:
                raise
            kill(child)


def _tracking(status):
    return status.get('mode') == 'tracking' and status.get('watchdog_active') is False \
        and status.get('output_ramp', 0) >= 1


def _fresh_status(client, node, since, condition, what, timeout=10.0):
    """The first /diagnostics status of ``node`` received after ``since`` (monotonic s)
    that meets ``condition`` (a restarted node's, not what its predecessor said)."""
    def met():
        status = client.node_status(node)
        return status.get('received', -math.inf) > since and condition(status)
    client.wait_for(met, timeout, what)
    return client.node_status(node)


def _recorded_move(client, method, distance, duration_s, period_s):
    """Start recording and a move of ``distance`` m from the held position; its dict."""
    return client.start_recorded_move(
        {'method': method, 'target_m': client.target_for(distance),
         'duration_s': float(duration_s), 'period_s': float(period_s)}, timeout=START_TIMEOUT_S)


def _running_again(client, t_restart, topic):
    """After a node was started again at ``t_restart`` (client clock): wait until the
    client hears it on ``topic`` (discovering a new node takes a while on a busy
    machine), the shaper holds and the controller tracks, then for SETTLE_S and a swing
    window.  Returns (the shaper's status, the time it settled, the recording)."""
    since = time.monotonic()
    client.wait_for(lambda: client.latest.get(topic, (-math.inf,))[0] > t_restart,
                    START_TIMEOUT_S, f'{topic} from the restarted node')
    shaper = _fresh_status(client, client.shaper, since, lambda s: s.get('state') == 'idle',
                           'the shaper holding', START_TIMEOUT_S)
    _fresh_status(client, client.controller, since, _tracking, 'the controller tracking',
                  START_TIMEOUT_S)
    t_settled = client.now() + SETTLE_S
    _sleep_until(client, t_settled + SWING_WINDOW_S)
    return shaper, t_settled, client.take_recording()


def _wait_for_progress(client, move, fraction):
    """Wait until the setpoint stream is ``fraction`` of the way through ``move``; a
    client that sees it only near the move's end (a starved process) cannot make a
    fault mid-move, and says so."""
    at = move['start_time'] + fraction * move['duration']
    client.wait_for(lambda: client.latest['setpoint'][0] >= at, move['duration'] + 10.0,
                    f'{fraction:.0%} of move {move["move_id"]}')
    late = client.latest['setpoint'][0] - at
    if late > LATE_S:
        raise RuntimeError(f'the client saw {fraction:.0%} of move {move["move_id"]} '
                           f'{late:.3f} s late: the fault would not be mid-move '
                           '(is the machine overloaded?)')


def _sleep_until(client, t):
    time.sleep(max(0.0, t - client.now()))


def _settled_time(t, window, outside):
    """Time of the first sample in ``window`` after which ``outside`` is false to its end."""
    index = np.flatnonzero(window)
    away = np.flatnonzero(outside[index])
    if away.size and away[-1] == index.size - 1:
        raise ValueError('it had not settled by the end of the window')
    return float(t[index[away[-1] + 1]] if away.size else t[index[0]])


def _stroke_margin(link, client):
    stroke = client.node_status(client.axis)['stroke_m']
    return float(min(np.min(link), stroke - np.max(link)))


def _swing_deg(truth, t_from, t_to, omega):
    """Amplitude (deg) of the true swing in [t_from, t_to] (the median over the window)."""
    keep = (truth['t'] >= t_from) & (truth['t'] <= t_to)
    if not np.any(keep):
        raise ValueError(f'no true_state samples in [{t_from:.3f}, {t_to:.3f}] s')
    return math.degrees(float(np.median(state_amplitude(
        truth['swing'][keep], truth['swing_velocity'][keep], omega))))


def _excited_deg(truth, t_from, t_to, omega):
    keep = (truth['t'] >= t_from) & (truth['t'] <= t_to)
    return math.degrees(excited_swing(truth['t'][keep], truth['link'][keep], omega))

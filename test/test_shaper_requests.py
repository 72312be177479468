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

"""The shaper node's parameters, requests and reports without ROS: servo.shaper_requests on a
ShaperCore planning inline, and servo.shaper_status."""
import math
from types import SimpleNamespace

import pytest

from swingfree_ros.rig.limits import hard_limits
from swingfree_ros.rig.params import RigParams
from swingfree_ros.ros.nodes.parameters import SHAPER_NODE
from swingfree_ros.servo.shaper_core import Events, ShaperCore
from swingfree_ros.servo.shaper_requests import goal_waypoints, limit_change_problem, \
    MAX_GOAL_POINTS, outside_hard, ShaperRequests
from swingfree_ros.servo.shaper_status import diagnostics_report, state_report
from swingfree_ros.servo.worker_pool import InlineRunner

HARD = hard_limits(RigParams.default())
RATE = 500.0


class Shaper(Events):
    """ShaperRequests over a core with the node's default parameters; logs and replies kept."""

    def __init__(self, **parameters):
        self.parameters = {**SHAPER_NODE.defaults(), **parameters}
        self.logged, self.replies = [], []
        self.core = ShaperCore(RATE, InlineRunner(), events=self)
        self.requests = ShaperRequests(self.core, HARD, self.parameters.get)

    def log(self, level, text):
        self.logged.append((level, text))

    def reply(self, success, message):
        self.replies.append((success, message))

    def measure(self, link=0.15, now=0.0):
        self.core.on_measurement(now, link, 0.0, now)
        self.core.tick(now)


def limits(**values):
    return {'min_position_m': 0.0, 'max_position_m': 0.6, 'max_velocity_m_s': 0.0,
            'max_acceleration_m_s2': 0.0, **values}


def test_soft_limits_outside_the_rig_are_named_with_the_hard_limit():
    assert outside_hard(HARD, limits()) is None
    assert 'below the rig\'s stroke' in outside_hard(HARD, limits(min_position_m=-0.1))
    assert 'beyond the rig\'s stroke' in outside_hard(HARD, limits(max_position_m=9.0))
    assert 'must be below max_position_m' in outside_hard(HARD, limits(min_position_m=0.5,
                                                                       max_position_m=0.4))
    assert 'at full spool' in outside_hard(HARD, limits(max_velocity_m_s=HARD.max_velocity * 2))
    assert 'at stall force' in outside_hard(
        HARD, limits(max_acceleration_m_s2=HARD.max_acceleration * 2))


def test_a_limit_change_is_checked_with_the_current_values_of_the_others():
    current = limits(min_position_m=0.1, max_position_m=0.5).get
    assert limit_change_problem(HARD, {'target_m': 9.0}, current) is None
    assert limit_change_problem(HARD, {'max_position_m': 0.55}, current) is None
    assert 'must be below' in limit_change_problem(HARD, {'min_position_m': 0.5}, current)
    # at start-up the others are not declared yet: only the changed one is checked
    assert limit_change_problem(HARD, {'min_position_m': 0.5}, lambda name: None) is None


@pytest.mark.parametrize('joints, points, reason', [
    (['swing'], [(1.0, [0.3], [], [])], "joint_names must be ['link']"),
    (['link'], [], 'at least one point'),
    (['link'], [(1.0, [0.3], [], [])] * (MAX_GOAL_POINTS + 1), f'at most {MAX_GOAL_POINTS}'),
    (['link'], [(1.0, [0.3, 0.4], [], [])], 'point 0: 2 positions for one joint'),
    (['link'], [(1.0, [0.3], [0.0, 0.0], [])], 'point 0: velocities must be empty or one'),
    (['link'], [(1.0, [0.3], [], []), (2.0, [math.nan], [], [])], 'point 1: a value is not'),
])
def test_a_malformed_goal_is_refused_with_the_point(joints, points, reason):
    with pytest.raises(ValueError, match=reason.replace('[', r'\[').replace(']', r'\]')):
        goal_waypoints('link', joints, points)


def test_goal_points_become_waypoints_with_what_was_given():
    points = [(1.0, [0.3], [0.1], []), (2.5, [0.4], [], [0.2])]
    first, second = goal_waypoints('link', ['link'], points)
    assert (first.time, first.position, first.velocity, first.acceleration) == \
        (1.0, 0.3, 0.1, None)
    assert (second.time, second.position, second.velocity, second.acceleration) == \
        (2.5, 0.4, None, 0.2)


def test_limits_of_zero_mean_the_rigs_speed_and_no_acceleration_check():
    shaper = Shaper(max_velocity_m_s=0.0, max_acceleration_m_s2=0.0)
    limits_now = shaper.requests.limits()
    assert limits_now.max_velocity == HARD.max_velocity
    assert limits_now.max_acceleration is None


def test_later_moves_use_a_trusted_identification_while_use_identified_holds():
    shaper = Shaper(period_s=1.4)
    estimate = SimpleNamespace(omega_n=4.2, zeta_for_shaping=0.03, trusted=True)
    shaper.requests._on_estimate(estimate, canceller=SimpleNamespace())
    values = shaper.requests.values()
    assert (values['omega_n_rad_s'], values['period_s'], values['damping']) == (4.2, 0.0, 0.03)
    assert shaper.requests.omega(values) == pytest.approx(4.2)
    shaper.parameters['use_identified'] = False
    assert shaper.requests.omega(shaper.requests.values()) == pytest.approx(2 * math.pi / 1.4)


def test_an_untrusted_estimate_is_reported_but_not_used():
    shaper = Shaper()
    shaper.requests._on_estimate(SimpleNamespace(omega_n=9.0, trusted=False), SimpleNamespace())
    assert shaper.requests.identified is None and not shaper.requests.using_identified()


def test_a_goal_before_any_measurement_is_refused_through_the_core():
    shaper = Shaper()
    assert shaper.requests.request_goal('link', ['link'], [(1.5, [0.3], [], [])], 0.0) is None
    assert shaper.requests.last_goal == 'refused: no measurement of the link yet'
    assert (shaper.core.refusals, shaper.core.last_refusal) == \
        (1, 'no measurement of the link yet')


def test_a_malformed_goal_is_returned_for_counting_not_refused():
    shaper = Shaper()
    reason = shaper.requests.request_goal('link', ['swing'], [(1.5, [0.3], [], [])], 0.0)
    assert reason.startswith('joint_names must be')
    assert shaper.requests.last_goal == f'refused: {reason}'
    assert shaper.core.refusals == 0


def test_a_goal_starts_a_move_and_says_so():
    shaper = Shaper()
    shaper.measure()
    assert shaper.requests.request_goal('link', ['link'], [(1.5, [0.3], [], [])], 0.01) is None
    shaper.core.tick(0.02)
    assert shaper.requests.last_goal.startswith('move 1 started: ramp_cycloid from 0.1500 m')
    assert ('info', f'goal: {shaper.requests.last_goal}') in shaper.logged
    assert shaper.core.active.move['source'] == 'goal'


def test_a_move_without_a_swing_frequency_is_refused_with_the_reason():
    shaper = Shaper(period_s=0.0)
    shaper.measure()
    shaper.requests.start_move(shaper.reply, 0.01)
    reason = ('no swing model: give omega_n_rad_s, period_s, rope_length_m, or pendulum_mass_kg '
              '+ pendulum_cg_distance_m + pendulum_inertia_cg_kg_m2 (0 = not given)')
    assert shaper.replies == [(False, reason)]
    assert shaper.core.refusals == 1
    assert ('warn', f'refused: {reason}') in shaper.logged


def test_an_identification_needs_a_measurement():
    shaper = Shaper()
    shaper.requests.identify(shaper.reply, 0.0)
    assert shaper.replies == [(False, 'no measurement of the link yet')]


@pytest.mark.parametrize('data, reason', [([0.1, 0.2], '2 values, expected [v]'),
                                          ([math.inf], 'not a plausible velocity'),
                                          ([100.0], 'not a plausible velocity')])
def test_a_bad_velocity_command_is_rejected(data, reason):
    shaper = Shaper()
    shaper.measure()
    assert shaper.requests.velocity_command(data, 0.01) == reason


def test_a_velocity_command_during_a_move_gets_the_cores_reason():
    shaper = Shaper()
    shaper.measure()
    shaper.requests.start_move(shaper.reply, 0.01)
    shaper.core.tick(0.02)
    assert shaper.requests.velocity_command([0.1], 0.03) == \
        'a move is running; wait for its end or stop it'


def test_the_reports_warn_while_waiting_and_name_the_last_refusal():
    shaper = Shaper()
    assert state_report(shaper.requests, 0.0)[:2] == (True, 'waiting')
    warning, message, values = diagnostics_report(shaper.requests, 0.0)
    assert (warning, message) == (True, 'waiting for joint_states: no setpoint published')
    assert math.isnan(values['held_position_m'])
    shaper.measure(0.2)
    shaper.core.refuse(shaper.reply, 'an example refusal')
    warning, message, values = diagnostics_report(shaper.requests, 0.02)
    assert not warning and message == 'idle; last refusal: an example refusal'
    assert values['held_position_m'] == 0.2 and values['refusals'] == 1
    assert state_report(shaper.requests, 0.02)[:2] == (False, 'idle')


def test_an_identification_in_progress_is_reported_as_recording():
    shaper = Shaper()
    shaper.measure(0.2)
    shaper.requests.identify(shaper.reply, 0.01)
    shaper.core.tick(0.02)
    warning, message, values = diagnostics_report(shaper.requests, 0.02)
    assert message == 'identifying' and values['identification'] == 'recording'
    assert 'identified_omega_n_rad_s' not in values       # no estimate yet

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

"""The driver contract's verdicts on readings made up here (servo.driver_contract, no DDS):
each check passes on a driver that keeps the rule and names the fault of one that does not;
the probe's doublet, its stops and its sign verdicts on a small axis-and-pendulum model."""
import math
import re

import numpy as np
import pytest

from swingfree_ros.servo import driver_contract as contract
from swingfree_ros.servo.driver_contract import Endpoint, FAIL, PASS, Pulse, Reading, SKIP
from swingfree_ros.shaping import Limits

HARD = Limits(0.0, 0.6, 0.45, 5.0)
G = 9.81


def readings(rate=500.0, count=500, offset=0.0, names=('link', 'swing'), link=0.15,
             swing=0.0, stamps=None, arrivals=None):
    """Readings of a driver at ``rate``: stamps on the arrival clock plus ``offset``."""
    t = np.arange(count) / rate
    stamps = t if stamps is None else np.asarray(stamps)
    arrivals = t if arrivals is None else np.asarray(arrivals)
    links = np.broadcast_to(link, t.shape)
    swings = np.broadcast_to(swing, t.shape)
    values = [(x, s)[:len(names)] for x, s in zip(links, swings)]
    return [Reading(1000.0 + a, a, 1000.0 + s + offset, tuple(names), tuple(v))
            for a, s, v in zip(arrivals, stamps, values)]


def test_a_reading_gives_a_joint_only_when_it_carries_it():
    reading = Reading(0.0, 0.0, 0.0, ('link', 'swing'), (0.1, 0.01))
    assert reading.value('link') == 0.1 and reading.value('swing') == 0.01
    assert reading.value('boom') is None
    assert Reading(0.0, 0.0, 0.0, ('link', 'swing'), (0.1,)).value('link') is None


def test_the_rate_is_the_servo_rate_within_ten_percent():
    assert contract.check_rate(readings(500.0), 500.0).status == PASS
    slow = contract.check_rate(readings(50.0, 50), 500.0)
    assert slow.status == FAIL and slow.detail.startswith('50.0 Hz received')
    assert contract.check_rate(readings(440.0), 500.0).status == FAIL
    assert contract.check_rate(readings(count=2), 500.0).status == FAIL


def test_jitter_allows_a_skipped_sample_but_not_an_unsteady_period():
    stamps = np.arange(500) / 500.0
    skipped = np.delete(stamps, [100, 300])
    verdict = contract.check_jitter(readings(count=498, stamps=skipped, arrivals=skipped), 0.1)
    assert verdict.status == PASS and '2 samples skipped' in verdict.detail
    shaken = stamps + np.random.default_rng(1).uniform(-0.8e-3, 0.8e-3, stamps.size)
    shaken.sort()
    assert contract.check_jitter(readings(stamps=shaken), 0.1).status == FAIL
    swapped = stamps.copy()
    swapped[[10, 11]] = swapped[[11, 10]]
    verdict = contract.check_jitter(readings(stamps=swapped), 0.1)
    assert verdict.status == FAIL and '1 of 499 stamps not later' in verdict.detail


def test_jitter_fails_when_an_arrival_gap_reaches_the_watchdog():
    arrivals = np.arange(500) / 500.0
    arrivals[250:] += 0.15
    verdict = contract.check_jitter(readings(arrivals=arrivals), 0.1)
    assert verdict.status == FAIL and "controller's watchdog (100 ms" in verdict.detail


@pytest.mark.parametrize('offset, status, words', [
    (0.002, PASS, '2.0 ms ahead of'), (-0.01, PASS, '10.0 ms behind'),
    (5.0, FAIL, '5.000 s ahead of'), (-0.06, FAIL, '60.0 ms behind')])
def test_the_stamps_must_be_on_this_computers_clock(offset, status, words):
    verdict = contract.check_stamp_offset(readings(offset=offset))
    assert verdict.status == status and words in verdict.detail


def test_the_joint_names_must_carry_the_link_and_the_swing():
    assert contract.check_joint_names(readings(), 'link', 'swing').status == PASS
    verdict = contract.check_joint_names(readings(names=('boom', 'swing')), 'link', 'swing')
    assert verdict.status == FAIL and "no joint 'link' in ['boom', 'swing']" in verdict.detail
    assert contract.check_joint_names(readings(names=('link',)), 'link', 'swing').status == FAIL
    alone = contract.check_joint_names(readings(names=('link',)), 'link', '')
    assert alone.status == PASS and 'no swing sensor' in alone.detail
    renamed = contract.check_joint_names(readings(names=('boom', 'rope')), 'boom', 'rope')
    assert renamed.status == PASS
    short = [Reading(0.0, 0.0, 0.0, ('link', 'swing'), (0.1,))] * 3
    assert contract.check_joint_names(short, 'link', 'swing').status == FAIL


def test_the_link_must_stay_in_the_stroke_and_the_swing_in_its_range():
    assert contract.check_stroke(readings(), 'link', 'swing', HARD).status == PASS
    verdict = contract.check_stroke(readings(link=0.65), 'link', 'swing', HARD)
    assert verdict.status == FAIL and 'outside the stroke [0, 0.6] m' in verdict.detail
    assert contract.check_stroke(readings(link=math.nan), 'link', 'swing', HARD).status == FAIL
    assert contract.check_stroke(readings(swing=4.0), 'link', 'swing', HARD).status == FAIL
    assert contract.check_stroke(readings(names=('boom', 'swing')), 'link', 'swing',
                                 HARD).status == SKIP


def test_the_endpoints_one_publisher_a_subscriber_and_compatible_qos():
    driver = Endpoint('/driver', 'RELIABLE', 'VOLATILE')
    assert contract.check_publisher([driver], '/joint_states', 5.0).status == PASS
    none = contract.check_publisher([], '/joint_states', 5.0)
    assert none.status == FAIL and 'none on /joint_states within 5 s' in none.detail
    two = contract.check_publisher([driver, Endpoint('/axis_sim_node', 'RELIABLE',
                                                     'VOLATILE')], '/joint_states', 5.0)
    assert two.status == FAIL and '/axis_sim_node, /driver' in two.detail
    assert contract.check_subscriber([], '/valve_command').status == FAIL
    assert contract.check_qos([driver], [driver]).status == PASS
    best_effort = Endpoint('/driver', 'BEST_EFFORT', 'VOLATILE', 'publishes BEST_EFFORT')
    verdict = contract.check_qos([best_effort], [driver])
    assert verdict.status == FAIL and '/driver: publishes BEST_EFFORT' in verdict.detail


def test_the_pulse_is_a_bounded_doublet_then_the_hold():
    pulse = Pulse(0.05, 0.2, 0.6)
    assert [pulse.command_at(t) for t in (-0.1, 0.0, 0.19, 0.2, 0.39, 0.4, 1.0)] == \
        [0.0, 0.05, 0.05, -0.05, -0.05, 0.0, 0.0]
    assert pulse.end == pytest.approx(1.0)
    for amplitude, duration in ((0.0, 0.2), (0.3, 0.2), (math.nan, 0.2), (0.05, 0.0),
                                (0.05, 1.5)):
        with pytest.raises(ValueError, match='probe'):
            Pulse(amplitude, duration)


def test_the_probe_is_refused_near_a_stroke_end_or_with_a_controller():
    assert contract.probe_refusal(0.15, HARD, [], 0) is None
    near = contract.probe_refusal(0.57, HARD, [], 0)
    assert '30 mm from a stroke end' in near
    assert 'publishes valve commands' in contract.probe_refusal(0.15, HARD,
                                                                ['/controller_node'], 0)
    assert 'were sent while listening' in contract.probe_refusal(0.15, HARD, [], 12)
    assert 'no valid link' in contract.probe_refusal(None, HARD, [], 0)


def test_a_probe_run_holds_when_the_link_nears_an_end_or_the_readings_stop():
    run = contract.ProbeRun(Pulse(0.05, 0.2, 0.6), HARD, 10.0)
    assert run.command(10.05, 0.3) == 0.05 and run.command(10.25, 0.3) == -0.05
    assert not run.finished(10.3)
    assert run.command(10.3, 0.02) == 0.0 and 'within 25 mm' in run.stopped
    assert run.end == pytest.approx(0.9)        # the hold from where it stopped
    assert run.command(10.35, 0.3) == 0.0
    assert run.finished(10.95)
    silent = contract.ProbeRun(Pulse(), HARD, 0.0)
    silent.command(0.01, 0.3)
    assert not silent.finished(0.1) and not silent.stopped
    assert not silent.finished(0.35) and silent.stopped.startswith('no reading for 0.34 s')
    assert silent.end == pytest.approx(0.95)


def _probe_readings(valve_sign=1.0, swing_sign=1.0, gain=0.6, period=1.4, noise=2e-5,
                    rate=500.0, pulse=Pulse()):
    """Baseline and probe readings of a first-order axis (20 ms lag) with a pendulum
    (eq. 4) driven by ``pulse`` from rest; the probe starts at t = 1 s."""
    rng = np.random.default_rng(3)
    wn, dt, h = 2.0 * math.pi / period, 1.0 / rate, 5e-4
    x, v, theta, omega, t = 0.3, 0.0, 0.0, 0.0, 0.0
    baseline, during = [], []
    for k in range(int((1.0 + pulse.end) * rate)):
        u = pulse.command_at(t - 1.0) if t >= 1.0 else 0.0
        for _ in range(int(round(dt / h))):
            a = (valve_sign * gain * u - v) / 0.02
            v += a * h
            x += v * h
            omega += (-wn ** 2 * theta - wn ** 2 / G * a) * h
            theta += omega * h
        t = (k + 1) * dt
        reading = Reading(t, t, t, ('link', 'swing'),
                          (x + rng.normal(0, noise), swing_sign * theta + rng.normal(0, noise)))
        (baseline if t < 1.0 else during).append(reading)
    run = contract.ProbeRun(pulse, HARD, 1.0)
    return baseline[-int(contract.BASELINE_S * rate):], during, run


def _judged(**model):
    baseline, during, run = _probe_readings(**model)
    return {v.name: v for v in contract.judge_probe(baseline, during, run, 'link', 'swing')}


def test_the_probe_passes_a_driver_with_the_contracts_signs():
    verdicts = _judged()
    assert [v.status for v in verdicts.values()] == [PASS] * 3, verdicts
    assert '(+u extends)' in verdicts['valve sign'].detail
    swing = re.search(r'went ([+-][\d.]+)°', verdicts['swing sign'].detail)
    assert float(swing.group(1)) < -0.3          # eq. 4: about -(ωn²/g) Δx of 6 mm


def test_the_probe_names_a_reversed_valve_and_a_reversed_swing():
    reversed_valve = _judged(valve_sign=-1.0)
    assert reversed_valve['valve sign'].status == FAIL
    assert '+u retracts' in reversed_valve['valve sign'].detail
    # the link moved the other way, and the swing against that: the swing is right
    assert reversed_valve['swing sign'].status == PASS
    reversed_swing = _judged(swing_sign=-1.0)
    assert reversed_swing['valve sign'].status == PASS
    assert reversed_swing['swing sign'].status == FAIL
    assert 'with the acceleration' in reversed_swing['swing sign'].detail


def test_the_probe_does_not_guess_a_sign_it_cannot_see():
    still = _judged(gain=0.0)
    assert still['valve sign'].status == FAIL and 'not above the noise' in \
        still['valve sign'].detail
    assert still['swing sign'].status == SKIP
    long_rope = _judged(period=20.0, noise=2e-4)      # 0.1 mm of noise, a 99 m rope
    assert long_rope['valve sign'].status == PASS
    assert long_rope['swing sign'].status == FAIL
    assert 'cannot be told' in long_rope['swing sign'].detail


def test_the_hold_fails_when_the_link_keeps_moving():
    baseline, during, run = _probe_readings()
    drifting = [Reading(r.wall, r.monotonic, r.stamp, r.names,
                        (r.positions[0] + 0.02 * (r.monotonic - 1.0), r.positions[1]))
                for r in during]
    hold = contract.judge_probe(baseline, drifting, run, 'link', 'swing')[2]
    assert hold.status == FAIL and 'mm/s' in hold.detail

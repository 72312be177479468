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

"""Figures of the simulated axis's ground truth (~/true_state) over a window of a recording.

The swing's amplitude comes from its state (metrics.state_amplitude, the median over the
window; unlike a fit of the potentiometer signal it needs no gap-free period, and a busy
machine leaves gaps), and the swing the link's own motion excites from the link alone
(metrics.excited_swing), which also catches a motion in quadrature with a swing, which
hardly changes its amplitude.  ``truth`` is a recording's 'true_state' series
(swingfree_ros.ros.live.recording); times are in seconds on its stamps.
"""
import math

import numpy as np

from swingfree_ros.estimation.metrics import excited_swing, state_amplitude


def settled_time(t, window, outside):
    """Time of the first sample in ``window`` after which ``outside`` is false to its end."""
    index = np.flatnonzero(window)
    away = np.flatnonzero(outside[index])
    if away.size and away[-1] == index.size - 1:
        raise ValueError('it had not settled by the end of the window')
    return float(t[index[away[-1] + 1]] if away.size else t[index[0]])


def swing_deg(truth, t_from, t_to, omega):
    """Amplitude (deg) of the true swing in [t_from, t_to] (the median over the window)."""
    keep = (truth['t'] >= t_from) & (truth['t'] <= t_to)
    if not np.any(keep):
        raise ValueError(f'no true_state samples in [{t_from:.3f}, {t_to:.3f}] s')
    return math.degrees(float(np.median(state_amplitude(
        truth['swing'][keep], truth['swing_velocity'][keep], omega))))


def excited_deg(truth, t_from, t_to, omega):
    """The swing (deg) the link's own motion in [t_from, t_to] excites
    (metrics.excited_swing)."""
    keep = (truth['t'] >= t_from) & (truth['t'] <= t_to)
    return math.degrees(excited_swing(truth['t'][keep], truth['link'][keep], omega))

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

"""Offline comparison of the moves in recorded bags (``swingfree compare``).

Every figure comes from :func:`swingfree_ros.estimation.metrics.recording_metrics`, the function
the live client (demo, ROS tests) uses on the same topics, and through it from
``move_metrics``, which the offline simulation uses: the residual swing and the
alignment on the potentiometer time base have one definition.
"The unshaped move at the same distance and duration" is the base profile alone
(cycloid, or 3-4-5 polynomial for poly345 bases): its measured residual if one of the
bags holds such a move, otherwise its residual from
:func:`swingfree_ros.estimation.analysis.residual`.
"""
import math
from pathlib import Path

import numpy as np

from swingfree_ros.estimation import analysis, metrics
from swingfree_ros.bags.common import BagError
from swingfree_ros.bags.reader import open_bag
from swingfree_ros.foundation.graph import DEFAULT_JOINT, DEFAULT_SWING_JOINT
from swingfree_ros.shaping import MoveSpec, plan_move

LEAD_S = 0.5        # data kept before a move starts (plots, swing offset)
#: the swing a move left is fitted up to this long after its end (or to the next move):
#: the same window as the live client's recordings (live.client run_move settle), so a
#: move's residual does not depend on how long the rig then stood still.
SETTLE_S = 3.0
MATCH_TOL = 1e-3    # same distance (m) / duration (s) for the unshaped reference
COLUMNS = [
    ('move', 'move', '{}'), ('method', 'method', '{}'), ('parameters', 'parameters', '{}'),
    ('duration_s', 'T s', '{:.3f}'), ('peak_swing_deg', 'peak deg', '{:.2f}'),
    ('residual_swing_deg', 'resid deg', '{:.3f}'),
    ('residual_swing_true_deg', 'resid true deg', '{:.3f}'),
    ('residual_relative', 'resid rel', '{:.3f}'),
    ('vs_unshaped', 'vs unshaped', '{:.3f}'),
    ('max_tracking_error_mm', 'track mm', '{:.2f}'),
    ('final_position_error_mm', 'final mm', '{:.2f}'),
    ('peak_command', 'peak u', '{:.3f}'), ('saturation_time_s', 'sat s', '{:.3f}'),
    ('integrity', 'integrity', '{}'),
]


def recorded_joints(moves):
    """(link, swing) joint names of the shaper that planned ``moves`` (their parameters
    ``joint`` and ``swing_joint``; ``link`` and ``swing`` in bags whose moves name none)."""
    for move in moves:
        parameters = move.info.get('parameters') or {}
        if 'joint' in parameters:
            if not parameters.get('swing_joint'):
                raise BagError('the shaper had no swing sensor (swing_joint empty): no swing '
                               'was recorded to compare')
            return parameters['joint'], parameters['swing_joint']
    return DEFAULT_JOINT, DEFAULT_SWING_JOINT


def _link_swing(series, joints=(DEFAULT_JOINT, DEFAULT_SWING_JOINT)):
    """(link, swing) columns of a JointState series by joint name."""
    index = {name: i for i, name in enumerate(series.names)}
    link, swing = joints
    if link not in index or swing not in index:
        raise BagError(f'joint states name {series.names}, expected {link} and {swing}')
    return series.position[:, index[link]], series.position[:, index[swing]]


def bag_recording(bag, joints=(DEFAULT_JOINT, DEFAULT_SWING_JOINT)):
    """The bag's series as {role: {'t', field: array}} (seconds, m, rad), time-sorted;
    ``joints``: the (link, swing) names of joint_states (the simulated axis's truth keeps
    the model's own)."""
    topics = bag.topics
    if not (bag.has('joint_states') and bag.has('setpoint')):
        raise BagError(f'{bag.path}: compare needs {topics["joint_states"]} and '
                       f'{topics["setpoint"]}')
    bag.load([topics[role] for role in ('joint_states', 'setpoint', 'true_state',
                                        'valve_command')])
    js = bag.series(topics['joint_states'])
    link, swing = _link_swing(js, joints)
    out = {'joint_states': _sorted({'t': js.stamp, 'link': link, 'swing': swing})}
    sp = bag.series(topics['setpoint'])
    out['setpoint'] = _sorted({'t': sp.stamp, 'position': sp.position})
    if bag.has('true_state'):
        true = bag.series(topics['true_state'])
        link, swing = _link_swing(true)
        out['true_state'] = _sorted({'t': true.stamp, 'link': link, 'swing': swing})
    if bag.has('valve_command'):
        cmd = bag.series(topics['valve_command'])
        out['valve_command'] = _sorted({'t': cmd.t, 'u': cmd.data[:, 0]})
    return out


def _sorted(columns):
    order = np.argsort(columns['t'], kind='stable')
    return {k: np.asarray(v)[order] for k, v in columns.items()}


def _window(recording, t0, t1):
    return {topic: {k: v[(cols['t'] >= t0) & (cols['t'] <= t1)] for k, v in cols.items()}
            for topic, cols in recording.items()}


def unshaped_method(info):
    """The base profile of a move, i.e. the same move without shaping."""
    parameters = info.get('parameters') or {}
    poly = 'poly345' in info.get('method', '') or parameters.get('base_profile') == 'poly345'
    return 'poly345' if poly else 'cycloid'


def _parameters(info):
    text = f'Y={info["distance"]:+.3f} m, wn={info["omega_n"]:.3f}'
    if info.get('damping'):
        text += f', z={info["damping"]:.3f}'
    if info.get('smoothing'):
        text += f', smooth={info["smoothing"]:.3f} s'
    if info.get('y1') is not None and info.get('method', '').startswith('ramp'):
        text += f', Y1={info["y1"]:.4f}'
    return text


def move_row(label, move, recording):
    """One table row (dict) for a move; series for the plots go in row['_series']."""
    info = move.info
    row = {'move': label, 'method': info.get('method', '?'), 'move_id': move.move_id,
           'parameters': _parameters(info), 'duration_s': float(info['duration']),
           'distance_m': float(info['distance']), 'omega_n': float(info['omega_n']),
           'start_time': move.start_time}
    end = move.start_time + float(info['duration'])
    window = _window(recording, move.start_time - LEAD_S, min(move.end_time, end + SETTLE_S))
    if window['joint_states']['t'].size < 10 or window['setpoint']['t'].size < 2:
        row['error'] = 'too few samples recorded for this move'
        return row
    row['_series'] = metrics.align_recording(window)
    try:
        figures = metrics.recording_metrics({**info, 'start_time': move.start_time}, window)
    except ValueError as error:
        row['error'] = f'no metrics: {error}'
        return row
    row.update(figures)
    row['max_tracking_error_mm'] = figures['max_tracking_error_m'] * 1e3
    row['final_position_error_mm'] = figures['final_position_error_m'] * 1e3
    return row


def _same_move(a, b):
    return (abs(abs(a['distance_m']) - abs(b['distance_m'])) < MATCH_TOL
            and abs(a['duration_s'] - b['duration_s']) < MATCH_TOL)


def _add_unshaped(rows, moves):
    """Residual relative to the unshaped move: measured if recorded, else analysed."""
    measured = [r for r in rows if 'residual_swing_deg' in r]
    for row in measured:
        info = moves[row['move']]
        base = unshaped_method(info)
        reference = next((r for r in measured if r['method'] == base and _same_move(r, row)),
                         None)
        if reference is not None and reference['residual_swing_deg'] > 0:
            row['unshaped_source'] = f'bag ({reference["move"]})'
            row['unshaped_residual_relative'] = reference['residual_relative']
        else:
            try:
                spec = MoveSpec(base, row['duration_s'], distance=row['distance_m'],
                                omega_n=row['omega_n'], damping=info.get('damping') or 0.0)
                row['unshaped_residual_relative'] = analysis.residual(
                    plan_move(spec), row['omega_n'], info.get('damping') or 0.0)
            except ValueError:  # e.g. a stop: no unshaped move of that kind exists
                continue
            row['unshaped_source'] = 'analysis'
        denominator = row['unshaped_residual_relative']
        row['vs_unshaped'] = row['residual_relative'] / denominator if denominator else math.nan


def compare_bags(paths, progress=None):
    """Rows (dicts) for every move in the bags, in bag order then start order."""
    if not paths:
        raise BagError('no bag given')
    rows, moves = [], {}
    for path in paths:
        with open_bag(path, progress=progress) as bag:
            found = bag.moves()
            if not found:
                raise BagError(f'{bag.path}: no moves in the bag (no move descriptions of '
                               'the shaper)')
            recording = bag_recording(bag, recorded_joints(found))
            for move in found:
                label = f'{Path(path).name}#{move.move_id}'
                moves[label] = move.info
                row = move_row(label, move, recording)
                row['integrity'] = bag.integrity.status
                if bag.integrity.status != 'verified':
                    row['integrity_detail'] = bag.integrity.describe()
                rows.append(row)
    _add_unshaped(rows, moves)
    return rows


def public(row):
    """The row without the plotting series (JSON/CSV ready)."""
    return {k: v for k, v in row.items() if not k.startswith('_')}


def format_table(rows):
    """A fixed-width text table of the rows (errors and unverified bags on their own line)."""
    header = [title for _, title, _ in COLUMNS]
    lines = []
    body = []
    for row in rows:
        cells = []
        for key, _, fmt in COLUMNS:
            value = row.get(key)
            cells.append('-' if value is None or (isinstance(value, float) and
                                                  math.isnan(value)) else fmt.format(value))
        body.append(cells)
    widths = [max(len(h), *(len(c[i]) for c in body)) if body else len(h)
              for i, h in enumerate(header)]
    lines.append('  '.join(h.ljust(w) for h, w in zip(header, widths)))
    for row, cells in zip(rows, body):
        lines.append('  '.join(c.ljust(w) for c, w in zip(cells, widths)))
        if 'error' in row:
            lines.append(f'    {row["move"]}: {row["error"]}')
    unverified = {row['move'].rsplit('#', 1)[0]: row['integrity_detail'] for row in rows
                  if 'integrity_detail' in row}
    for bag, detail in unverified.items():
        lines.append(f'{bag}: {detail}')
    return '\n'.join(lines)


def plot_rows(rows, out_dir):
    """Per-move figures in the layout of the paper's Figs 13-16 and a method overlay."""
    from swingfree_ros.foundation.plots import pyplot
    plt = pyplot()

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    plotted = [r for r in rows if '_series' in r]
    for row in plotted:
        s = row['_series']
        t = s['t'] - row['start_time']
        fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
        top.plot(t, s['setpoint'], label='shaped input y (setpoint)')
        top.plot(t, s['link'], label='link x (potentiometer)')
        if 'link_true' in s:
            top.plot(t, s['link_true'], '--', label='link x (ground truth)')
        top.set_ylabel('position (m)')
        top.legend(loc='lower right', fontsize=8)
        bottom.plot(t, np.degrees(s['swing']), label='swing θ (potentiometer)')
        if 'swing_true' in s:
            bottom.plot(t, np.degrees(s['swing_true']), '--', label='swing θ (ground truth)')
        bottom.axvline(row['duration_s'], color='grey', lw=0.8)
        bottom.set_xlabel('time since move start (s)')
        bottom.set_ylabel('swing (deg)')
        bottom.legend(loc='upper right', fontsize=8)
        fig.suptitle(f'{row["move"]}: {row["method"]}, {row["parameters"]}, '
                     f'T={row["duration_s"]:.2f} s', fontsize=9)
        name = out / f'move_{_slug(row["move"])}_{row["method"]}.png'
        fig.savefig(name, dpi=110)
        plt.close(fig)
        written.append(name)
    if plotted:
        fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
        for row in plotted:
            s = row['_series']
            t = s['t'] - row['start_time']
            label = f'{row["method"]} ({row["move"]})'
            top.plot(t, s['setpoint'] - s['setpoint'][0], label=label)
            swing = s.get('swing_true', s['swing'])
            bottom.plot(t, np.degrees(swing), label=label)
        top.set_ylabel('shaped input y − start (m)')
        bottom.set_ylabel('swing θ (deg)')
        bottom.set_xlabel('time since move start (s)')
        top.legend(fontsize=7)
        fig.suptitle('methods overlaid (swing: ground truth where recorded)', fontsize=9)
        name = out / 'overlay.png'
        fig.savefig(name, dpi=110)
        plt.close(fig)
        written.append(name)
    return written


def _slug(text):
    return ''.join(c if c.isalnum() else '_' for c in text)

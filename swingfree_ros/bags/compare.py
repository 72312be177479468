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

A bag is read once, front to back (:func:`swingfree_ros.bags.windows.cut_windows`): each
move's window is cut out of the streams as they go by and its row is computed as soon as
the window is complete, so memory holds a few windows, never the recording.  A bag whose
stamps lie (:mod:`swingfree_ros.bags.stamps`) says so under the table, and a move whose
window the stamps do not place says so in its row.  Many bags are compared side by side
by :func:`compare_fleet` (in worker processes or on a Dask cluster:
:mod:`swingfree_ros.bags.fleet`), each bag exactly as on its own.
"""
import math
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from swingfree_ros.bags.common import BagError, read_failure
from swingfree_ros.bags.fleet import run_each
from swingfree_ros.bags.reader import MoveLog, open_bag
from swingfree_ros.bags.windows import cut_windows, Span, Stream
from swingfree_ros.estimation import analysis, metrics
from swingfree_ros.foundation.graph import DEFAULT_JOINT, DEFAULT_SWING_JOINT
from swingfree_ros.shaping import MoveSpec, plan_move

LEAD_S = 0.5        # data kept before a move starts (plots, swing offset)
#: the swing a move left is fitted up to this long after its end (or to the next move):
#: the same window as the live client's recordings (live.client run_move settle), so a
#: move's residual does not depend on how long the rig then stood still.
SETTLE_S = 3.0
MATCH_TOL = 1e-3    # same distance (m) / duration (s) for the unshaped reference
PENDING_WINDOWS = 8   # complete windows waiting for their fit while the bag is read
TOO_FEW = 'too few samples recorded for this move'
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


def _link_swing(columns, names, joints=(DEFAULT_JOINT, DEFAULT_SWING_JOINT)):
    """(link, swing) columns of a JointState stream by joint name."""
    index = {name: i for i, name in enumerate(names or ())}
    link, swing = joints
    if link not in index or swing not in index:
        raise BagError(f'joint states name {list(names or ())}, expected {link} and {swing}')
    return {'link': columns['position'][:, index[link]],
            'swing': columns['position'][:, index[swing]]}


class _Measurements:
    """The measurements' columns, every joint: which are the link and the swing is known
    from the moves (recorded_joints), which may come later in the bag than the first
    measurements."""

    def __init__(self):
        self.names = []

    def __call__(self, columns, names):
        self.names = list(names or ())
        return {'positions': columns['position']}

    def link_swing(self, window, joints):
        """The window of the measurements as (t, link, swing), by the joints' names."""
        picked = _link_swing({'position': window.get('positions', np.zeros((0, 0)))},
                             self.names, joints) if window['t'].size else \
            {'link': window['t'], 'swing': window['t']}
        return {'t': window['t'], **picked}


def streams():
    """What a comparison reads: role -> how its window is cut (the commands carry no
    stamp; the simulated axis's truth keeps the model's own joint names)."""
    return {
        'joint_states': Stream(False, _Measurements()),
        'setpoint': Stream(False, lambda columns, names: {'position': columns['position']}),
        'true_state': Stream(False, _link_swing),
        'valve_command': Stream(True, lambda columns, names: {'u': columns['data'][:, 0]}),
    }


class _MoveWindows:
    """Anchors a window at every move description as the bag is read."""

    def __init__(self, bag):
        self.move_topic = bag.topics['move']
        self.topics = (self.move_topic,)
        self.log = MoveLog(bag.path, bag.end_ns * 1e-9)
        self.joints = None      # (link, swing) once a move names them (recorded_joints)

    def joints_so_far(self):
        """recorded_joints of the moves read so far, without going over them each time."""
        return self.joints or recorded_joints(())

    def __call__(self, batch, collector):
        columns = batch.columns.get(self.move_topic)
        if columns is None:
            return
        found = self.log.take(columns)
        if self.joints is None and any('joint' in (m.info.get('parameters') or {})
                                       for m in found):
            self.joints = recorded_joints(found)
        for key, move in enumerate(found, len(self.log.moves) - len(found)):
            if key:
                collector.shrink(key - 1, self.log.moves[key - 1].end_time)
            end = move.start_time + float(move.info['duration'])
            collector.add(Span(key, move.position, move.start_time - LEAD_S,
                               min(move.end_time, end + SETTLE_S), move.receipt_offset))


@dataclass
class BagComparison:
    """The rows of one bag (before the unshaped reference, which may come from another)."""

    path: str
    rows: list = field(default_factory=list)
    infos: dict = field(default_factory=dict)     # row label -> move description


def compare_bag(path, progress=None, keep_series=False, fits_beside=True):
    """The rows of every move in one bag, in the order recorded (series for plots with
    ``keep_series``).  With ``fits_beside`` the fits of complete windows run in a second
    thread beside the reading (for a bag compared alone; a worker of a fleet keeps to one
    core, so that N workers use N)."""
    with open_bag(path, progress=progress) as bag:
        topics = bag.topics
        if not bag.has('move'):
            raise BagError(f'{bag.path}: no moves in the bag (no move descriptions of '
                           'the shaper)')
        if not (bag.has('joint_states') and bag.has('setpoint')):
            raise BagError(f'{bag.path}: compare needs {topics["joint_states"]} and '
                           f'{topics["setpoint"]}')
        read = {role: stream for role, stream in streams().items() if bag.has(role)}
        measurements = read['joint_states'].take
        anchor, clocks = _MoveWindows(bag), {}
        rows, pending = {}, deque()
        # numpy and the decompressor release the GIL, so a second thread overlaps the fits
        # with the reading; at most PENDING_WINDOWS wait, so memory stays bounded
        with ThreadPoolExecutor(max_workers=1) if fits_beside else _Here() as fits:
            for span, window in cut_windows(bag, read, anchor, clocks):
                move = anchor.log.moves[span.key]
                window['joint_states'] = measurements.link_swing(
                    window['joint_states'], anchor.joints_so_far())
                pending.append((span.key, fits.submit(
                    _row, f'{Path(path).name}#{move.move_id}', move, window, keep_series)))
                while len(pending) > PENDING_WINDOWS:
                    key, future = pending.popleft()
                    rows[key] = future.result()
            for key, future in pending:
                rows[key] = future.result()
        lying = [c for c in clocks.values() if not c.clean]
        stamps = '; '.join(c.describe() for c in lying)
        result = BagComparison(str(path))
        for key, move in enumerate(anchor.log.moves):
            row = rows[key]
            if lying and row.get('error') == TOO_FEW:
                row['error'] = ('its window cannot be placed: too few samples at its times '
                                'where it was recorded (the stamps of '
                                f'{", ".join(c.topic for c in lying)} lie)')
            row['integrity'] = bag.integrity.status
            if bag.integrity.status != 'verified':
                row['integrity_detail'] = bag.integrity.describe()
            if stamps:
                row['stamps_detail'] = stamps
            result.rows.append(row)
            result.infos[row['move']] = move.info
        return result


class _Here:
    """An executor that runs what it is given at once, in this thread."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def submit(self, function, *args):
        future = Future()
        future.set_result(function(*args))
        return future


def _row(label, move, window, keep_series):
    row = move_row(label, move, window)
    if not keep_series:
        row.pop('_series', None)
    return row


def compare_outcome(path, progress=None, keep_series=False, fits_beside=True):
    """compare_bag as (BagComparison, None), or (None, the one-line reason) when the bag
    cannot be compared: what a worker hands back, so one bad bag fails alone."""
    try:
        return compare_bag(path, progress, keep_series, fits_beside), None
    except (ValueError, OSError) as error:
        return None, str(error) or type(error).__name__
    except Exception as error:  # a parser's failure on a damaged file, as the CLI words it
        return None, str(read_failure([path], error))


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


def move_row(label, move, window):
    """One table row (dict) for a move from its window ({role: {'t', column: array}});
    series for the plots go in row['_series']."""
    info = move.info
    row = {'move': label, 'method': info.get('method', '?'), 'move_id': move.move_id,
           'parameters': _parameters(info), 'duration_s': float(info['duration']),
           'distance_m': float(info['distance']), 'omega_n': float(info['omega_n']),
           'start_time': move.start_time}
    if window['joint_states']['t'].size < 10 or window['setpoint']['t'].size < 2:
        row['error'] = TOO_FEW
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


def bags_in(paths):
    """The bags named: a directory that is no bag itself but holds bag directories stands
    for them (in name order); anything else is passed on as it is."""
    found = []
    for path in map(Path, paths):
        inner = sorted(p for p in path.iterdir() if (p / 'metadata.yaml').is_file()) \
            if path.is_dir() and not (path / 'metadata.yaml').exists() else []
        found += inner or [path]
    return found


@dataclass
class Fleet:
    """The rows of every bag that compared, and (bag, reason) for each that did not."""

    rows: list
    failures: list

    def error(self):
        """The one-line error for the bags that failed (None: none did)."""
        if not self.failures:
            return None
        if len(self.failures) == 1 and not self.rows:
            return self.failures[0][1]
        return (f'{len(self.failures)} bag(s) could not be compared: '
                + '; '.join(reason for _, reason in self.failures))


def compare_fleet(paths, progress=None, keep_series=False, jobs=1, scheduler=None):
    """Compare every bag of ``paths`` (directories of bags expanded), each as on its own,
    in bag order then recording order; ``jobs`` worker processes or the Dask cluster at
    ``scheduler`` share the bags.  A bag that fails is reported, the others compare."""
    bags = bags_in(paths)
    if not bags:
        raise BagError('no bag given')
    alone = jobs == 1 and scheduler is None      # a progress bar only from this process
    outcomes = run_each(compare_outcome, bags, jobs=jobs, scheduler=scheduler,
                        progress=progress if alone else False, keep_series=keep_series,
                        fits_beside=alone)
    rows, infos, failures = [], {}, []
    for path, (result, reason) in zip(bags, outcomes):
        if result is None:
            failures.append((str(path), reason))
            continue
        rows += result.rows
        infos.update(result.infos)
    _add_unshaped(rows, infos)
    return Fleet(rows, failures)


def compare_bags(paths, progress=None, keep_series=False, jobs=1, scheduler=None):
    """Rows (dicts) for every move in the bags, in bag order then the order recorded;
    raises BagError when a bag cannot be compared."""
    fleet = compare_fleet(paths, progress, keep_series, jobs, scheduler)
    if fleet.failures:
        raise BagError(fleet.error() if len(fleet.failures) > 1 else fleet.failures[0][1])
    return fleet.rows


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
    for key, prefix in (('integrity_detail', ''), ('stamps_detail', 'stamps: ')):
        details = {row['move'].rsplit('#', 1)[0]: row[key] for row in rows if key in row}
        for bag, detail in details.items():
            lines.append(f'{bag}: {prefix}{detail}')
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

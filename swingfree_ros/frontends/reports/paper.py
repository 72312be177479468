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

"""`swingfree paper`: the paper's simulation figures 3-10 and its key numbers.

Each figure is one function ``fig(case, path)`` registered with ``@figure(file name)``;
adding a figure (e.g. closed-loop ones) is one function plus its decorator.  Rows of the
key-numbers table are registered the same way with ``@numbers``.

The time-response figures (4, 5, 7, 8) follow the paper's layout (shaped input y, link x,
swing theta).  Here the link follows y exactly and the swing comes from the nonlinear
pendulum, paper eq. 2, integrated with scipy (a ramp's velocity steps applied as the
impulses they are: I0 d(theta') = -m r cos(theta) dv).  The pendulum is the rig's
(m = 2 kg, r = 0.40 m, docs/design.md §4) with IG set so that its period is the paper's
1.4 s.  Robustness figures (6, 9, 10) use ``analysis.residual_vs_ratio``.
"""
from dataclasses import dataclass
import functools
import math
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from swingfree_ros.estimation import analysis
from swingfree_ros.foundation.physics import GRAVITY, inertia_for_frequency
from swingfree_ros.foundation.plots import plot_robustness, pyplot
from swingfree_ros.estimation.metrics import residual_from_amplitude, swing_amplitude
from swingfree_ros.foundation.params import setting, table_of, validate_fields
from swingfree_ros.rig import RigParams
from swingfree_ros.rig.params import PENDULUM
from swingfree_ros.shaping import MoveSpec, plan_move
from swingfree_ros.servo.simulation import simulate_closed_loop

RATIOS = np.linspace(0.5, 1.5, 201)


@dataclass(frozen=True)
class PaperCase:
    """The paper's data: Y = 0.3 m, tn = 1.4 s, tau = 1.8 s (sections 3-4); the pendulum
    is the default rig's (m, r) with IG set for the period.  Checked against
    :data:`PAPER_CASE`."""

    distance: float = setting(0.3, 'm', 'Move distance Y.', low=0.0, low_open=True)
    period: float = setting(1.4, 's', 'Swing period tn the moves are shaped for.', low=0.0,
                            low_open=True)
    duration: float = setting(1.8, 's', 'Move time tau.', low=0.0, low_open=True)
    mass: float = setting(PENDULUM['mass_kg'].default, 'kg', 'Pendulum mass m.', low=0.0,
                          low_open=True)
    cg_distance: float = setting(PENDULUM['cg_distance_m'].default, 'm', 'Hook to centre of '
                                 'gravity r.', low=0.0, low_open=True)

    def __post_init__(self):
        validate_fields(self, PAPER_CASE)
        if self.inertia_g < 0.0:
            raise ValueError(f'period {self.period} s is shorter than a point mass at '
                             f'cg_distance {self.cg_distance} m can swing')

    @property
    def omega(self):
        return 2 * math.pi / self.period

    @property
    def inertia_g(self):
        """IG giving the period: eq. 5 solved for IG."""
        return inertia_for_frequency(self.mass, self.cg_distance, self.omega)

    def plan(self, method, duration=None, **extra):
        return plan_move(MoveSpec(method, self.duration if duration is None else duration,
                                  distance=self.distance, period=self.period, **extra))


#: the paper case as parameters.
PAPER_CASE = table_of(PaperCase, 'paper case')


def pendulum_response(plan, case, t_end, points=1501):
    """(t, theta) of the nonlinear pendulum (eq. 2) hanging from a link that follows plan."""
    m, r = case.mass, case.cg_distance
    i0 = case.inertia_g + m * r * r
    steps = dict(plan.velocity_steps)
    breaks = sorted({0.0, plan.duration, t_end} | set(steps))
    t_eval = np.linspace(0.0, t_end, points)

    def rhs(t, state):
        acc = plan.sample(np.array(t))[2]
        return [state[1], -(m * r * math.cos(state[0]) * acc
                            + m * GRAVITY * r * math.sin(state[0])) / i0]

    state = np.zeros(2)
    theta = np.zeros_like(t_eval)
    for a, b in zip(breaks[:-1], breaks[1:]):
        if a in steps:
            state[1] -= m * r * math.cos(state[0]) * steps[a] / i0
        sol = solve_ivp(rhs, (a, b), state, method='DOP853', rtol=1e-10, atol=1e-12,
                        max_step=0.01, dense_output=True)
        inside = (t_eval >= a) & (t_eval <= b)
        theta[inside] = sol.sol(t_eval[inside])[0]
        state = sol.y[:, -1].copy()
    return t_eval, theta


def simulated_residual(plan, case, theta_t=None):
    """Residual (fraction of an unshaped step) of the nonlinear swing after the move."""
    t, theta = theta_t if theta_t is not None else \
        pendulum_response(plan, case, plan.duration + 3 * case.period)
    amplitude = swing_amplitude(t, theta, plan.duration, case.omega, search=0.05)
    return residual_from_amplitude(amplitude, plan.distance, case.omega)


_FIGURES = {}
_NUMBERS = []


def figure(filename):
    """Register ``function(case, path)`` as producing ``filename``."""
    def register(function):
        _FIGURES[filename] = function
        return function
    return register


def numbers(function):
    """Register ``function(case) -> [(quantity, paper value, this package)]``."""
    _NUMBERS.append(function)
    return function


def _time_response(plan, case, path, title):
    plt = pyplot()
    t_end = max(5.0, plan.duration + 2.5 * case.period)
    t, theta = pendulum_response(plan, case, t_end)
    y = plan.sample(t)[0]
    res = simulated_residual(plan, case, (t, theta))
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax1.plot(t, y, label='shaped input y')
    ax1.plot(t, y, '--', label='link x (follows y)')
    ax1.set_ylabel('displacement (m)')
    ax1.legend(loc='lower right', fontsize=8)
    ax1.grid(alpha=0.3)
    ax2.plot(t, np.degrees(theta), color='C3')
    ax2.axvline(plan.duration, color='0.5', lw=0.8, ls=':')
    ax2.set_ylabel('swing θ (deg)')
    ax2.set_xlabel('time (s)')
    ax2.grid(alpha=0.3)
    ax2.text(0.99, 0.95, f'residual {100 * res:.2f} % '
             f'({analysis.swing_amplitude_deg(res, plan.distance, case.omega):.2f}° amplitude)',
             transform=ax2.transAxes, ha='right', va='top', fontsize=8)
    ax1.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _robustness(curves, path, title):
    plot_robustness(curves, RATIOS, path, title)


@figure('fig03_y1_y2_vs_tau.png')
def fig03(case, path):
    """Fig. 3: Y1 and Y2 of a unit swing-free move vs travelling time (eq. 12)."""
    plt = pyplot()
    taus = np.linspace(0.5, 4.0, 141)
    split = [plan_move(MoveSpec('ramp_cycloid', tau, distance=1.0, period=case.period))
             for tau in taus]
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(taus, [p.y1 for p in split], label='Y1 (cycloid)')
    ax.plot(taus, [p.y2 for p in split], label='Y2 (ramp)')
    ax.axvline(case.period, color='0.5', lw=0.8, ls=':')
    ax.axhline(0.0, color='0.3', lw=0.6)
    ax.set_xlabel('travelling time τ (s)')
    ax.set_ylabel('distance (unit move)')
    ax.set_ylim(-2, 3)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(f'Fig. 3: swing-free split, tn = {case.period} s', fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@figure('fig04_ramp_cycloid.png')
def fig04(case, path):
    plan = case.plan('ramp_cycloid')
    _time_response(plan, case, path, f'Fig. 4: cycloid + ramp, Y1 = {plan.y1:.4f} m, '
                   f'Y2 = {plan.y2:.4f} m (eq. 12), τ = {case.duration} s')


@figure('fig05_ramp_custom_0p15.png')
def fig05(case, path):
    _time_response(case.plan('ramp_custom', y1=0.15), case, path,
                   'Fig. 5: cycloid + ramp with Y1 = Y2 = 0.15 m (not eq. 12)')


@figure('fig07_zv_cycloid.png')
def fig07(case, path):
    plan = case.plan('zv')
    _time_response(plan, case, path, f'Fig. 7: cycloid {plan.info["base_duration"]:.2f} s '
                   f'convolved with ZV (+{plan.impulses[0][1]:.2f} s)')


@figure('fig08_cycloid.png')
def fig08(case, path):
    _time_response(case.plan('cycloid'), case, path,
                   f'Fig. 8: unshaped cycloid, τ = {case.duration} s')


def _tau14_plans(case):
    """The paper's robustness cases, both moves 1.4 s long: cycloid + ramp over tau = 1.4 s,
    and a 0.7 s cycloid convolved with ZV (+0.7 s).  Equal total time is the reading under
    which Fig. 10's conclusion holds (method 1 more robust); a 1.4 s cycloid with ZV
    (2.1 s in all) would have the wider band."""
    ramp = case.plan('ramp_cycloid', duration=1.4)
    zv = case.plan('zv', duration=1.4)
    return ramp, zv


@figure('fig06_robustness_ramp_tau1p4.png')
def fig06(case, path):
    ramp, _ = _tau14_plans(case)
    _robustness({'method 1: cycloid + ramp, τ = 1.4 s': analysis.residual_vs_ratio(ramp, RATIOS)},
                path, 'Fig. 6: residual swing vs frequency error, method 1')


@figure('fig09_robustness_zv_tau1p4.png')
def fig09(case, path):
    _, zv = _tau14_plans(case)
    _robustness({'method 2: 0.7 s cycloid * ZV, 1.4 s': analysis.residual_vs_ratio(zv, RATIOS)},
                path, 'Fig. 9: residual swing vs frequency error, method 2')


@figure('fig10_robustness_compare_tau1p4.png')
def fig10(case, path):
    ramp, zv = _tau14_plans(case)
    _robustness({'method 1 (ramp + cycloid, 1.4 s)': analysis.residual_vs_ratio(ramp, RATIOS),
                 'method 2 (ZV * 0.7 s cycloid, 1.4 s)': analysis.residual_vs_ratio(zv, RATIOS)},
                path, 'Fig. 10: both methods, both moves 1.4 s long')


EQUAL_TIME_METHODS = ('ramp_cycloid', 'ramp_poly345', 'zv', 'mzv', 'zvd', 'ei', 'cycloid')


@figure('fig10b_robustness_equal_time_1p8.png')
def fig10b(case, path):
    _robustness({m: analysis.residual_vs_ratio(case.plan(m), RATIOS) for m in EQUAL_TIME_METHODS},
                path, f'All methods at the same total time {case.duration} s '
                      f'(Y = {case.distance} m, tn = {case.period} s)')


@functools.lru_cache(maxsize=8)
def _closed_loop_run(case, method, y1=None):
    """The move in closed loop on the default rig (full model, default P controller,
    simulated potentiometers), its pendulum set to the case's; from the rig's start."""
    rig = RigParams.default().with_pendulum(period_s=case.period, mass_kg=case.mass,
                                            cg_distance_m=case.cg_distance)
    extra = {} if y1 is None else {'y1': y1}
    spec = case.plan(method, **extra).spec.replace(start=rig.cylinder.start_position_m)
    return simulate_closed_loop(plan_move(spec), rig, model='full', seed=0,
                                settle_s=max(3.0, 2.5 * case.period))


def _closed_loop_figure(run, path, title):
    """Shaped input y, link response x and swing θ of a closed-loop run (Figs 4/5/7/8)."""
    plt = pyplot()
    t = run.t - run.move_start
    m = run.metrics()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax1.plot(t, run.setpoint_position, label='shaped input y')
    ax1.plot(t, run.x, '--', label='link x (closed loop, hydraulic axis)')
    ax1.set_ylabel('displacement (m)')
    ax1.legend(loc='lower right', fontsize=8)
    ax2.plot(t, np.degrees(run.theta), color='C3', label='swing θ')
    ax2.set_ylabel('swing θ (deg)')
    ax2.set_xlabel('time (s)')
    ax2.text(0.99, 0.95, f'residual {m["residual_swing_true_deg"]:.3f}° '
             f'({100 * m["residual_relative_true"]:.2f} %); peak tracking error '
             f'{1e3 * m["max_tracking_error_true_m"]:.1f} mm',
             transform=ax2.transAxes, ha='right', va='top', fontsize=8)
    for ax in (ax1, ax2):
        ax.axvline(run.plan.duration, color='0.5', lw=0.8, ls=':')
        ax.grid(alpha=0.3)
    ax1.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _potentiometer_figure(run, case, path, title):
    """Simulated potentiometer swing beside the ideal simulation (layout of Figs 13-16)."""
    plt = pyplot()
    t = run.t - run.move_start
    t_ideal, theta_ideal = pendulum_response(run.plan, case, float(t[-1]))
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax1.plot(t, run.setpoint_position, label='shaped input y')
    ax1.plot(t, run.x_measured, lw=0.8, label='link x (potentiometer)')
    ax1.set_ylabel('displacement (m)')
    ax1.legend(loc='lower right', fontsize=8)
    ax2.plot(t, np.degrees(run.theta_measured), lw=0.7, color='0.4',
             label='θ potentiometer (closed-loop simulation)')
    ax2.plot(t_ideal, np.degrees(theta_ideal), color='C3', lw=1.0,
             label='θ ideal simulation (link follows y)')
    ax2.set_ylabel('swing θ (deg)')
    ax2.set_xlabel('time (s)')
    ax2.legend(loc='upper right', fontsize=8)
    for ax in (ax1, ax2):
        ax.axvline(run.plan.duration, color='0.5', lw=0.8, ls=':')
        ax.grid(alpha=0.3)
    ax1.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@figure('fig04c_closed_loop_ramp_cycloid.png')
def fig04_closed_loop(case, path):
    _closed_loop_figure(_closed_loop_run(case, 'ramp_cycloid'), path,
                        'Fig. 4 in closed loop: cycloid + ramp (eq. 12) on the hydraulic axis')


@figure('fig05c_closed_loop_ramp_custom_0p15.png')
def fig05_closed_loop(case, path):
    _closed_loop_figure(_closed_loop_run(case, 'ramp_custom', 0.15), path,
                        'Fig. 5 in closed loop: Y1 = Y2 = 0.15 m on the hydraulic axis')


@figure('fig07c_closed_loop_zv_cycloid.png')
def fig07_closed_loop(case, path):
    _closed_loop_figure(_closed_loop_run(case, 'zv'), path,
                        'Fig. 7 in closed loop: cycloid convolved with ZV on the hydraulic axis')


@figure('fig08c_closed_loop_cycloid.png')
def fig08_closed_loop(case, path):
    _closed_loop_figure(_closed_loop_run(case, 'cycloid'), path,
                        'Fig. 8 in closed loop: unshaped cycloid on the hydraulic axis')


@figure('fig13_potentiometer_ramp_cycloid.png')
def fig13(case, path):
    _potentiometer_figure(_closed_loop_run(case, 'ramp_cycloid'), case, path,
                          'Fig. 13 (simulated rig): cycloid + ramp, Y1 = 0.1185, Y2 = 0.1815 m')


@figure('fig14_potentiometer_ramp_custom_0p15.png')
def fig14(case, path):
    _potentiometer_figure(_closed_loop_run(case, 'ramp_custom', 0.15), case, path,
                          'Fig. 14 (simulated rig): Y1 = Y2 = 0.15 m')


@figure('fig15_potentiometer_zv_cycloid.png')
def fig15(case, path):
    _potentiometer_figure(_closed_loop_run(case, 'zv'), case, path,
                          'Fig. 15 (simulated rig): cycloid convolved with ZV')


@figure('fig16_potentiometer_cycloid.png')
def fig16(case, path):
    _potentiometer_figure(_closed_loop_run(case, 'cycloid'), case, path,
                          'Fig. 16 (simulated rig): unshaped cycloid, τ = 1.8 s')


@figure('overview_swing_free.png')
def overview(case, path):
    """README picture: the paper's idea in one figure (references, swing, robustness)."""
    plt = pyplot()
    plans = {'unshaped cycloid': case.plan('cycloid'),
             'method 1: ramp + cycloid (eq. 12)': case.plan('ramp_cycloid'),
             'method 2: cycloid * ZV impulses': case.plan('zv')}
    fig = plt.figure(figsize=(10, 5.2))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.25, 1))
    ax_y, ax_theta = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[1, 0])
    ax_r = fig.add_subplot(grid[:, 1])
    t_end = case.duration + 2.5 * case.period
    for label, plan in plans.items():
        t, theta = pendulum_response(plan, case, t_end, points=1200)
        ax_y.plot(t, plan.sample(t)[0], label=label)
        ax_theta.plot(t, np.degrees(theta))
        ax_r.plot(RATIOS, 100 * analysis.residual_vs_ratio(plan, RATIOS), label=label)
    for ax in (ax_y, ax_theta):
        ax.axvline(case.duration, color='0.5', lw=0.8, ls=':')
        ax.grid(alpha=0.3)
    ax_y.set_ylabel('link position y (m)')
    ax_y.legend(fontsize=8, loc='lower right')
    ax_y.set_title(f'{case.distance} m in {case.duration} s, swing period {case.period} s',
                   fontsize=10)
    ax_theta.set_ylabel('swing θ (deg)')
    ax_theta.set_xlabel('time (s)')
    ax_r.axhline(5.0, color='0.5', lw=0.8, ls='--')
    ax_r.set_xlabel("true / assumed swing frequency ω'/ωn")
    ax_r.set_ylabel('residual swing (% of unshaped step)')
    ax_r.set_ylim(0, 80)
    ax_r.grid(alpha=0.3)
    ax_r.set_title('robustness to a wrong swing frequency', fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


@numbers
def _eq12_numbers(case):
    plan = case.plan('ramp_cycloid')
    return [('Y1 for τ = 1.8 s, tn = 1.4 s (eq. 12)', '0.1185 m', f'{plan.y1:.4f} m'),
            ('Y2 for τ = 1.8 s, tn = 1.4 s (eq. 12)', '0.1815 m', f'{plan.y2:.4f} m')]


@numbers
def _zv_numbers(case):
    plan = case.plan('zv')
    t2 = plan.impulses[0][1]
    return [('ZV second impulse π/ωn', '0.7 s (ωn = 4.5 rad/s: 0.698 s)', f'{t2:.4f} s'),
            ('ZV amplitudes', '1/2, 1/2', ', '.join(f'{a:g}' for a in plan.impulses[1])),
            ('ZV move: cycloid + shaper', '1.1 s + 0.7 s = 1.8 s',
             f'{plan.info["base_duration"]:.2f} s + {t2:.2f} s = {plan.duration:.2f} s')]


def _residual_row(case, label, paper, plan):
    linear = plan.residual()
    simulated = simulated_residual(plan, case)
    return (label, paper, f'{100 * linear:.2f} % linear, {100 * simulated:.2f} % nonlinear '
            f'({analysis.swing_amplitude_deg(simulated, plan.distance, case.omega):.2f}°)')


@numbers
def _residual_numbers(case):
    return [
        _residual_row(case, 'residual, cycloid + ramp with eq. 12 (Fig. 4)', 'no swing',
                      case.plan('ramp_cycloid')),
        _residual_row(case, 'residual, Y1 = Y2 = 0.15 m (Fig. 5)', 'keeps swinging',
                      case.plan('ramp_custom', y1=0.15)),
        _residual_row(case, 'residual, cycloid * ZV (Fig. 7)', 'no swing', case.plan('zv')),
        _residual_row(case, 'residual, unshaped cycloid 1.8 s (Fig. 8)',
                      'keeps swinging (≈ 30 %, docs/design.md §3)', case.plan('cycloid')),
    ]


@numbers
def _robustness_numbers(case):
    rows = []
    for method, paper in (('ramp_cycloid', '≈ 7 % (docs/design.md §3)'),
                          ('zv', '≈ 11 % (docs/design.md §3)')):
        rows.append((f"residual at ω'/ωn = 0.9, {method}, 1.8 s", paper,
                     f'{100 * case.plan(method).residual(0.9):.2f} %'))
    ramp, zv = _tau14_plans(case)
    for label, plan in (('method 1, 1.4 s', ramp), ('method 2, 1.4 s', zv)):
        low, high = analysis.plan_band_width(plan)
        rows.append((f'5 % band of {label}', 'method 1 more robust (Fig. 10)',
                     f"ω'/ωn {low:.3f} .. {high:.3f}"))
    return rows


@numbers
def _closed_loop_numbers(case):
    rows = []
    for label, paper_value, method, y1 in (
            ('cycloid + ramp, eq. 12 (Fig. 13)', 'swing-free', 'ramp_cycloid', None),
            ('Y1 = Y2 = 0.15 m (Fig. 14)', 'keeps swinging', 'ramp_custom', 0.15),
            ('cycloid * ZV (Fig. 15)', 'swing-free', 'zv', None),
            ('unshaped cycloid (Fig. 16)', 'keeps swinging', 'cycloid', None)):
        m = _closed_loop_run(case, method, y1).metrics()
        rows.append((f'closed-loop residual on the simulated rig, {label}', paper_value,
                     f'{m["residual_swing_deg"]:.3f}° potentiometer, '
                     f'{100 * m["residual_relative_true"]:.2f} % true; peak tracking error '
                     f'{1e3 * m["max_tracking_error_true_m"]:.1f} mm'))
    return rows


def key_numbers(case=PaperCase()):
    """[(quantity, paper, this package)] of every registered row function."""
    return [row for function in _NUMBERS for row in function(case)]


def markdown_table(rows):
    lines = ['| quantity | paper | swingfree_ros |', '|---|---|---|']
    lines += [f'| {q} | {p} | {v} |' for q, p, v in rows]
    return '\n'.join(lines) + '\n'


def write_report(out_dir, case=PaperCase(), only=None, table=True):
    """Write the registered figures (all, or those in ``only``) and, with ``table``,
    ``paper_numbers.md`` into out_dir; return (paths written, key-number rows)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for filename, function in _FIGURES.items():
        if only and filename not in only:
            continue
        function(case, out / filename)
        written.append(out / filename)
    rows = key_numbers(case) if table else []
    if table:
        path = out / 'paper_numbers.md'
        path.write_text('# Key numbers: Alici, Kapucu & Baysec (2000) vs swingfree_ros\n\n'
                        + markdown_table(rows))
        written.append(path)
    return written, rows


def figure_names():
    return list(_FIGURES)

"""Parameters of the simulated rig (docs/design.md §4), loaded from YAML and validated.

Every field carries its unit in its name, exactly as in ``config/rig_default.yaml``.
Validation happens at construction so a bad set is refused before any simulation
runs, with the offending parameter named in the error.
"""
from dataclasses import asdict, dataclass, field, fields, replace
import math
from pathlib import Path

from swingfree_ros import physics
from swingfree_ros.paths import config_path, load_yaml

DEFAULT_FILE = 'rig_default.yaml'
# Upper ends of the pendulum's parameters: beyond any suspended load, and small enough
# that eq. 5 (m r^2, m g r) stays far from overflow.
MAX_PENDULUM_MASS_KG = 1.0e6
MAX_PENDULUM_LENGTH_M = 1.0e3
MAX_PENDULUM_INERTIA_KG_M2 = 1.0e12
#: Longest true pendulum period (s); a simple pendulum with it would be 250 km long.
MAX_PENDULUM_PERIOD_S = 1.0e3


class RigParameterError(ValueError):
    """A rig parameter outside its allowed range; the message names it."""


def _check(name, value, low=None, high=None, low_open=False, high_open=False):
    """Refuse a non-finite value or one outside [low, high] (open ends if asked)."""
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise RigParameterError(f'{name} must be a finite number, got {value!r}')
    if low is not None and (value < low or (low_open and value == low)):
        bracket = '(' if low_open else '['
        raise RigParameterError(f'{name} = {value} is outside {bracket}{low}, '
                                f'{high if high is not None else "inf"}]')
    if high is not None and (value > high or (high_open and value == high)):
        bracket = ')' if high_open else ']'
        low_text = '-inf' if low is None else low
        raise RigParameterError(f'{name} = {value} is outside [{low_text}, {high}{bracket}')


@dataclass(frozen=True)
class Supply:
    supply_pressure_pa: float = 7.0e6
    tank_pressure_pa: float = 0.0
    pressure_clamp_below_tank_pa: float = 1.0e5
    pressure_clamp_factor: float = 1.3

    def validate(self, prefix):
        _check(f'{prefix}.tank_pressure_pa', self.tank_pressure_pa, 0.0)
        _check(f'{prefix}.supply_pressure_pa', self.supply_pressure_pa, self.tank_pressure_pa,
               low_open=True)
        _check(f'{prefix}.pressure_clamp_below_tank_pa', self.pressure_clamp_below_tank_pa, 0.0)
        _check(f'{prefix}.pressure_clamp_factor', self.pressure_clamp_factor, 1.0, 10.0)


@dataclass(frozen=True)
class Cylinder:
    piston_area_m2: float = 8.04e-4
    annulus_area_m2: float = 4.90e-4
    stroke_m: float = 0.60
    start_position_m: float = 0.15
    dead_volume_a_m3: float = 6.0e-5
    dead_volume_b_m3: float = 6.0e-5
    bulk_modulus_pa: float = 1.0e9
    internal_leakage_m3_per_s_pa: float = 2.0e-13

    def validate(self, prefix):
        _check(f'{prefix}.piston_area_m2', self.piston_area_m2, 0.0, low_open=True)
        _check(f'{prefix}.annulus_area_m2', self.annulus_area_m2, 0.0, self.piston_area_m2,
               low_open=True)
        _check(f'{prefix}.stroke_m', self.stroke_m, 0.0, low_open=True)
        _check(f'{prefix}.start_position_m', self.start_position_m, 0.0, self.stroke_m)
        _check(f'{prefix}.dead_volume_a_m3', self.dead_volume_a_m3, 0.0, low_open=True)
        _check(f'{prefix}.dead_volume_b_m3', self.dead_volume_b_m3, 0.0, low_open=True)
        _check(f'{prefix}.bulk_modulus_pa', self.bulk_modulus_pa, 1.0e6, 1.0e11)
        _check(f'{prefix}.internal_leakage_m3_per_s_pa', self.internal_leakage_m3_per_s_pa, 0.0)


@dataclass(frozen=True)
class Valve:
    flow_coefficient_m3_per_s_sqrt_pa: float = 2.14e-7
    overlap: float = 0.01
    leakage_opening: float = 0.005
    smoothing_pressure_pa: float = 2.0e5
    spool_frequency_hz: float = 60.0
    spool_damping: float = 0.7

    def validate(self, prefix):
        _check(f'{prefix}.flow_coefficient_m3_per_s_sqrt_pa',
               self.flow_coefficient_m3_per_s_sqrt_pa, 0.0, low_open=True)
        _check(f'{prefix}.overlap', self.overlap, 0.0, 0.5)
        _check(f'{prefix}.leakage_opening', self.leakage_opening, 0.0, 0.5)
        _check(f'{prefix}.smoothing_pressure_pa', self.smoothing_pressure_pa, 0.0, 1.0e7,
               low_open=True)
        _check(f'{prefix}.spool_frequency_hz', self.spool_frequency_hz, 1.0, 400.0)
        # underdamped only: the spool stage is advanced by its exact underdamped solution
        _check(f'{prefix}.spool_damping', self.spool_damping, 0.05, 0.99)


@dataclass(frozen=True)
class Link:
    mass_kg: float = 25.0
    viscous_friction_n_s_per_m: float = 1000.0
    end_stop_stiffness_n_per_m: float = 1.0e7
    end_stop_damping_n_s_per_m: float = 5.0e3

    def validate(self, prefix):
        _check(f'{prefix}.mass_kg', self.mass_kg, 0.0, low_open=True)
        _check(f'{prefix}.viscous_friction_n_s_per_m', self.viscous_friction_n_s_per_m, 0.0)
        _check(f'{prefix}.end_stop_stiffness_n_per_m', self.end_stop_stiffness_n_per_m, 0.0,
               1.0e9, low_open=True)
        _check(f'{prefix}.end_stop_damping_n_s_per_m', self.end_stop_damping_n_s_per_m, 0.0)


@dataclass(frozen=True)
class Pendulum:
    mass_kg: float = 2.0
    cg_distance_m: float = 0.40
    inertia_cg_kg_m2: float = 0.0676
    gravity_m_per_s2: float = physics.GRAVITY

    def validate(self, prefix):
        _check(f'{prefix}.mass_kg', self.mass_kg, 0.0, MAX_PENDULUM_MASS_KG, low_open=True)
        _check(f'{prefix}.cg_distance_m', self.cg_distance_m, 0.0, MAX_PENDULUM_LENGTH_M,
               low_open=True)
        _check(f'{prefix}.inertia_cg_kg_m2', self.inertia_cg_kg_m2, 0.0,
               MAX_PENDULUM_INERTIA_KG_M2)
        _check(f'{prefix}.gravity_m_per_s2', self.gravity_m_per_s2, 0.0, low_open=True)

    @property
    def inertia_pivot_kg_m2(self):
        """I0 = IG + m r² (paper eq. 5)."""
        return self.inertia_cg_kg_m2 + self.mass_kg * self.cg_distance_m ** 2

    @property
    def omega_n(self):
        """Natural frequency of small swings, ωn = sqrt(m g r / I0) (paper eq. 5)."""
        return physics.natural_frequency(self.mass_kg, self.cg_distance_m,
                                         self.inertia_cg_kg_m2, self.gravity_m_per_s2)

    @property
    def period_s(self):
        return 2.0 * math.pi / self.omega_n

    def with_period(self, period_s):
        """The same pendulum with IG changed so that its small-swing period is ``period_s``.

        A compound pendulum cannot swing faster than a point mass at r (IG = 0):
        ωn² ≤ g / r, so shorter periods are refused naming the limit.
        """
        _check('true_period_s', period_s, 0.0, MAX_PENDULUM_PERIOD_S, low_open=True)
        limit = 2.0 * math.pi * math.sqrt(self.cg_distance_m / self.gravity_m_per_s2)
        if period_s < limit:
            raise RigParameterError(
                f'true_period_s = {period_s} is shorter than the point-mass limit '
                f'2*pi*sqrt(r/g) = {limit:.4f} s for cg_distance_m = {self.cg_distance_m}')
        omega = 2.0 * math.pi / period_s
        inertia_cg = physics.inertia_for_frequency(self.mass_kg, self.cg_distance_m, omega,
                                                   self.gravity_m_per_s2)
        return replace(self, inertia_cg_kg_m2=max(0.0, inertia_cg))


@dataclass(frozen=True)
class Potentiometer:
    """One potentiometer: ``bits``-bit counts over [range_min, range_max] (m or rad)."""
    bits: int = 12
    range_min: float = -0.034
    range_max: float = 0.634
    gain_error: float = 0.0
    offset: float = 0.0
    noise_counts_rms: float = 0.5

    def validate(self, prefix, unit):
        if not isinstance(self.bits, int) or isinstance(self.bits, bool) \
                or not 1 <= self.bits <= 24:
            raise RigParameterError(f'{prefix}.bits must be an integer in [1, 24], '
                                    f'got {self.bits!r}')
        _check(f'{prefix}.range_min_{unit}', self.range_min)
        _check(f'{prefix}.range_max_{unit}', self.range_max, self.range_min, low_open=True)
        _check(f'{prefix}.gain_error', self.gain_error, -0.5, 0.5)
        _check(f'{prefix}.offset_{unit}', self.offset)
        _check(f'{prefix}.noise_counts_rms', self.noise_counts_rms, 0.0, 1000.0)

    @property
    def resolution(self):
        """One count in m or rad."""
        return (self.range_max - self.range_min) / (2 ** self.bits)


def _default_swing_pot():
    return Potentiometer(range_min=-2.8597, range_max=2.8597)


@dataclass(frozen=True)
class RigParams:
    """The whole rig; ``RigParams.default()`` is config/rig_default.yaml."""
    supply: Supply = field(default_factory=Supply)
    cylinder: Cylinder = field(default_factory=Cylinder)
    valve: Valve = field(default_factory=Valve)
    link: Link = field(default_factory=Link)
    pendulum: Pendulum = field(default_factory=Pendulum)
    link_pot: Potentiometer = field(default_factory=Potentiometer)
    swing_pot: Potentiometer = field(default_factory=_default_swing_pot)
    substeps_per_tick: int = 4

    def __post_init__(self):
        self.supply.validate('supply')
        self.cylinder.validate('cylinder')
        self.valve.validate('valve')
        self.link.validate('link')
        self.pendulum.validate('pendulum')
        self.link_pot.validate('potentiometers.link', 'm')
        self.swing_pot.validate('potentiometers.swing', 'rad')
        substeps = self.substeps_per_tick
        if not isinstance(substeps, int) or isinstance(substeps, bool) \
                or not 1 <= substeps <= 100:
            raise RigParameterError('integration.substeps_per_tick must be an integer in '
                                    f'[1, 100], got {self.substeps_per_tick!r}')

    @classmethod
    def default(cls):
        return cls.from_yaml(config_path(DEFAULT_FILE))

    @classmethod
    def from_yaml(cls, path):
        """Load a rig file; unknown or missing keys are errors naming the key."""
        path = Path(path)
        try:
            data = load_yaml(path)
        except ValueError as error:
            raise RigParameterError(str(error)) from None
        if not isinstance(data, dict):
            raise RigParameterError(f'{path}: expected a mapping of rig sections')
        return cls.from_dict(data, source=str(path))

    @classmethod
    def from_dict(cls, data, source='rig'):
        data = dict(data)
        sections = {}
        for name, kind in (('supply', Supply), ('cylinder', Cylinder), ('valve', Valve),
                           ('link', Link), ('pendulum', Pendulum)):
            sections[name] = kind(**_section(data, name, kind, source))
        pots = data.pop('potentiometers', None)
        if not isinstance(pots, dict):
            raise RigParameterError(f'{source}: missing section potentiometers')
        pots = dict(pots)
        for name, unit in (('link', 'm'), ('swing', 'rad')):
            raw = pots.pop(name, None)
            if not isinstance(raw, dict):
                raise RigParameterError(f'{source}: missing section potentiometers.{name}')
            suffix = f'_{unit}'
            renamed = {key[:-len(suffix)] if key.endswith(suffix) else key: value
                       for key, value in raw.items()}
            known = {f.name for f in fields(Potentiometer)}
            unknown = set(renamed) - known
            if unknown:
                raise RigParameterError(f'{source}: unknown key(s) in potentiometers.{name}: '
                                        f'{", ".join(sorted(unknown))}')
            sections[f'{name}_pot'] = Potentiometer(**renamed)
        if pots:
            raise RigParameterError(f'{source}: unknown section(s) potentiometers.'
                                    f'{", ".join(sorted(pots))}')
        integration = data.pop('integration', {}) or {}
        substeps = integration.pop('substeps_per_tick', 4)
        if integration:
            raise RigParameterError(f'{source}: unknown key(s) in integration: '
                                    f'{", ".join(sorted(integration))}')
        if data:
            raise RigParameterError(f'{source}: unknown section(s) {", ".join(sorted(data))}')
        return cls(substeps_per_tick=substeps, **sections)

    def to_dict(self):
        """The YAML layout of :meth:`from_dict` (round-trips)."""
        out = {name: asdict(getattr(self, name))
               for name in ('supply', 'cylinder', 'valve', 'link', 'pendulum')}
        out['potentiometers'] = {
            name: {(f'{key}_{unit}' if key in ('range_min', 'range_max', 'offset') else key): value
                   for key, value in asdict(getattr(self, f'{name}_pot')).items()}
            for name, unit in (('link', 'm'), ('swing', 'rad'))}
        out['integration'] = {'substeps_per_tick': self.substeps_per_tick}
        return out

    def with_pendulum(self, period_s=None, mass_kg=None, cg_distance_m=None):
        """A copy whose true pendulum differs (robustness runs, paper Figs 6, 9, 10, 17).

        Mass and length are replaced first; ``period_s`` then sets IG to give that period.
        """
        pendulum = self.pendulum
        if mass_kg is not None:
            pendulum = replace(pendulum, mass_kg=mass_kg)
        if cg_distance_m is not None:
            pendulum = replace(pendulum, cg_distance_m=cg_distance_m)
        pendulum.validate('pendulum')
        if period_s is not None:
            pendulum = pendulum.with_period(period_s)
        return replace(self, pendulum=pendulum)


def _section(data, name, kind, source):
    raw = data.pop(name, None)
    if not isinstance(raw, dict):
        raise RigParameterError(f'{source}: missing section {name}')
    known = {f.name for f in fields(kind)}
    unknown = set(raw) - known
    if unknown:
        raise RigParameterError(f'{source}: unknown key(s) in {name}: '
                                f'{", ".join(sorted(unknown))}')
    missing = known - set(raw)
    if missing:
        raise RigParameterError(f'{source}: missing key(s) in {name}: '
                                f'{", ".join(sorted(missing))}')
    return raw

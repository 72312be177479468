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

"""Parameter schema: each parameter described once, checked in one way, with one wording.

A :class:`Param` says what a setting is — name, type (that of its default), unit,
default, allowed range or choices, a one-line description, read-only — and a
:class:`Table` holds the parameters of one configurable thing (controller gains, a rig
file section, a node).  From a table come

* the validation, :meth:`Param.check` and :meth:`Table.validate`: a bad value is a
  :class:`ParameterError` ``<name> must be a number in [low, high] (<unit>), got
  <value>`` (a choice: ``unknown <name> <value>; choose one of a, b``), the same text for
  the ROS-free dataclasses and the nodes' parameter callbacks;
* the rclpy parameter descriptors (``swingfree_ros.ros.nodes.descriptors.declare_parameters``);
* the defaults of ``config/swingfree.yaml`` (checked against the node tables by a test);
* the parameter tables of the documentation (:func:`markdown`, ``swingfree params``).

A dataclass declares its fields with :func:`setting` (the field name is the parameter
name); :func:`table_of` reads its table and :func:`validate_fields` checks an instance.
A bound may also be the name of another parameter of the same table (a stroke end, the
piston area), checked against that parameter's value.
"""
import argparse
from dataclasses import dataclass, field, fields, replace
import math
import numbers

#: the value types a parameter may have (a list: of strings).
TYPES = (float, int, bool, str, list)
_TYPE_NAMES = {float: 'double', int: 'integer', bool: 'bool', str: 'string',
               list: 'string list'}


class ParameterError(ValueError):
    """A parameter value outside its allowed range or choices; the message names it."""


def _number(value):
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _fmt(value):
    return f'{value:g}' if isinstance(value, float) else str(value)


@dataclass(frozen=True)
class Param:
    """One parameter.  ``low``/``high`` are numbers, names of a sibling parameter, or None
    (unbounded); ``low_open``/``high_open`` exclude the bound itself."""

    name: str
    default: object
    description: str
    unit: str = ''
    low: object = None
    high: object = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple = None
    read_only: bool = False

    def __post_init__(self):
        if self.type not in TYPES:
            raise TypeError(f'parameter {self.name}: unsupported type {type(self.default)}')
        if self.choices is not None:
            object.__setattr__(self, 'choices', tuple(self.choices))
        if not isinstance(self.low, str) and not isinstance(self.high, str):
            self.check(self.default)        # a bad default fails on import

    @property
    def type(self):
        """float, int, bool, str or list: the type of the default."""
        return list if isinstance(self.default, tuple) else type(self.default)

    @property
    def type_name(self):
        return _TYPE_NAMES[self.type]

    def renamed(self, name, **changes):
        """The same parameter under another name (and other fields changed)."""
        return replace(self, name=name, **changes)

    def range_text(self, low=None, high=None, labels=None):
        """The allowed range alone: '(0, 5]', 'one of a, b', '' (anything of the type).

        ``low``/``high`` are the values of bounds that name a sibling parameter, shown
        under ``labels.get(name, name)``.
        """
        if self.choices:
            return f'one of {", ".join(self.choices)}'
        if self.type not in (float, int):
            return ''
        return (f'{"(" if self.low_open or self.low is None else "["}'
                f'{self._bound_text(self.low, low, "-inf", labels)}, '
                f'{self._bound_text(self.high, high, "inf", labels)}'
                f'{")" if self.high_open or self.high is None else "]"}')

    def allowed(self, low=None, high=None, labels=None):
        """The allowed values in words, e.g. 'a number in (0, 5] (deg)'."""
        what = {float: 'a number', int: 'an integer', bool: 'true or false',
                str: 'a string', list: 'a list of strings'}[self.type]
        text = self.range_text(low, high, labels)
        unit = f' ({self.unit})' if self.unit else ''
        if self.type in (float, int):
            return f'{what} in {text}{unit}'
        return f'{what}, {text}' if text else what

    @staticmethod
    def _bound_text(declared, value, infinite, labels):
        """A declared bound: a number, a sibling's name (with its value if known) or none."""
        if declared is None:
            return infinite
        if isinstance(declared, str):
            name = (labels or {}).get(declared, declared)
            return f'{name} = {_fmt(value)}' if value is not None else name
        return _fmt(declared)

    def check(self, value, label=None, low=None, high=None, error=ParameterError,
              labels=None):
        """Refuse ``value`` (``error`` naming ``label``, default the name) unless allowed.

        ``low``/``high`` are the values of bounds that name a sibling parameter (shown
        under ``labels``).
        """
        label = self.name if label is None else label
        if self.choices is not None and self.type is str:
            if not isinstance(value, str) or value not in self.choices:
                raise error(f'unknown {label} {value!r}; choose one of '
                            f'{", ".join(self.choices)}')
            return
        low, high = (self._resolved(declared, given)
                     for declared, given in ((self.low, low), (self.high, high)))
        if self._fits(value, low, high):
            return
        raise error(f'{label} must be {self.allowed(low, high, labels)}, got {value!r}')

    def argument(self, text):
        """The value of a command-line word, checked: an argparse ``type``, so a bad word
        is a usage error naming the allowed range."""
        try:
            value = self.type(text) if self.type in (float, int) else text
            self.check(value)
        except (ValueError, ParameterError):
            raise argparse.ArgumentTypeError(f'must be {self.allowed()}, got {text}') \
                from None
        return value

    def _resolved(self, declared, given):
        if not isinstance(declared, str):
            return declared
        if given is None:
            raise TypeError(f'{self.name}: checking needs the value of {declared}')
        return given

    def _fits(self, value, low, high):
        if self.type is bool:
            return isinstance(value, bool)
        if self.type is str:
            return isinstance(value, str)
        if self.type is list:
            return isinstance(value, (list, tuple)) and all(
                isinstance(v, str) and (self.choices is None or v in self.choices)
                for v in value)
        if not _number(value) or (self.type is int and not isinstance(value, numbers.Integral)):
            return False
        if not math.isfinite(value):
            return False
        if low is not None and (value < low or (self.low_open and value == low)):
            return False
        return high is None or not (value > high or (self.high_open and value == high))


def Float(name, default, unit, description, **limits):
    """A floating-point parameter (``low``, ``high``, ``low_open``, ``high_open``, ...)."""
    return Param(name, float(default), description, unit, **limits)


def Int(name, default, unit, description, **limits):
    """An integer parameter."""
    return Param(name, int(default), description, unit, **limits)


def Bool(name, default, description, **options):
    """A true/false parameter."""
    return Param(name, bool(default), description, **options)


def Text(name, default, description, choices=None, **options):
    """A string parameter, optionally one of ``choices``."""
    return Param(name, str(default), description, choices=choices, **options)


def TextList(name, default, description, **options):
    """A list-of-strings parameter (kept as a tuple, so the table stays immutable)."""
    return Param(name, tuple(default), description, **options)


class Table:
    """The parameters of one configurable thing, in declaration order."""

    def __init__(self, title, params):
        self.title = title
        self._params = {}
        for param in params:
            if param.name in self._params:
                raise ValueError(f'{title}: parameter {param.name} declared twice')
            self._params[param.name] = param
        for param in self._params.values():
            for bound in (param.low, param.high):
                if isinstance(bound, str) and bound not in self._params:
                    raise ValueError(f'{title}: {param.name} is bounded by unknown {bound}')
        self.validate(self.defaults())      # a bad default fails on import

    def __iter__(self):
        return iter(self._params.values())

    def __getitem__(self, name):
        return self._params[name]

    def __contains__(self, name):
        return name in self._params

    def __len__(self):
        return len(self._params)

    @property
    def names(self):
        return list(self._params)

    def defaults(self):
        """{name: default} (lists as lists, as a parameter file gives them)."""
        return {p.name: list(p.default) if p.type is list else p.default for p in self}

    def with_defaults(self, **defaults):
        """A copy whose named parameters have other defaults (checked)."""
        unknown = set(defaults) - set(self._params)
        if unknown:
            raise ValueError(f'{self.title}: no parameter(s) {", ".join(sorted(unknown))}')
        return Table(self.title, [replace(p, default=p.type(defaults[p.name]))
                                  if p.name in defaults else p for p in self])

    def validate(self, values, prefix='', labels=None, error=ParameterError):
        """Check every ``{name: value}`` (unknown names are refused; a bound naming a
        sibling takes the sibling's value from ``values``, else its default).

        ``prefix`` and ``labels`` ({name: shown name}) say how the error names it.
        """
        labels = labels or {}
        for name, value in values.items():
            if name not in self._params:
                raise error(f'{prefix}{name}: not a parameter of {self.title}')
            param = self._params[name]
            low, high = (values.get(b, self._params[b].default) if isinstance(b, str) else b
                         for b in (param.low, param.high))
            param.check(value, prefix + labels.get(name, name), low, high, error, labels)


def setting(default, unit, description, **limits):
    """A dataclass field that is a parameter; its name is the field's (see table_of)."""
    return field(default=default, metadata={'param': dict(
        default=default, unit=unit, description=description, **limits)})


def table_of(cls, title=None):
    """The Table of a dataclass whose fields are declared with :func:`setting`."""
    params = []
    for item in fields(cls):
        spec = item.metadata.get('param')
        if spec is not None:
            kind = Int if isinstance(spec['default'], int) and not isinstance(
                spec['default'], bool) else Float
            options = {k: v for k, v in spec.items() if k not in ('default', 'unit',
                                                                  'description')}
            params.append(kind(item.name, spec['default'], spec['unit'], spec['description'],
                               **options))
    return Table(title or cls.__name__, params)


def validate_fields(instance, table, prefix='', labels=None, error=ParameterError):
    """Check the fields of a dataclass instance against its table."""
    table.validate({name: getattr(instance, name) for name in table.names}, prefix, labels,
                   error)


def markdown(table):
    """A markdown table of ``table``: parameter, type, default, unit, range, description."""
    lines = ['| parameter | type | default | unit | range | description |',
             '|---|---|---|---|---|---|']
    for param in table:
        default = param.default
        shown = (str(default).lower() if param.type is bool
                 else repr(default) if param.type is str
                 else ', '.join(default) if param.type is list
                 else _fmt(default))
        note = ' Read-only.' if param.read_only else ''
        lines.append(f'| `{param.name}` | {param.type_name} | `{shown}` | {param.unit} | '
                     f'{param.range_text()} | {param.description}{note} |')
    return '\n'.join(lines) + '\n'

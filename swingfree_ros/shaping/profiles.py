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

"""Point-to-point base profiles in normalised form (unit distance, unit duration).

Each profile gives, for the normalised time ``x = t / tau`` in [0, 1], the position
fraction ``p(x)``, its derivatives, its running integral (used by the corner-smoothing
filter) and the Laplace transform of its velocity ``L(s) = int_0^1 p'(x) exp(-s x) dx``
in closed form.  A move of distance ``D`` and duration ``tau`` then has the velocity
transform ``D * L(p * tau)`` at the complex frequency ``p`` (the residual swing of
docs/design.md §2 is built from it in ``swingfree_ros.estimation.analysis``).

Profiles: the cycloid (paper eq. 7), the ramp (paper eq. 8) and the 3-4-5 polynomial
(the classic smooth cam law, zero velocity and acceleration at both ends).
"""
import numpy as np

# Gauss-Legendre rule on [0, 1]: exact to rounding for these smooth integrands where the
# closed forms lose digits (small |s|, removable singularities); 24 nodes integrate
# p'(x) exp(-s x) to ~1e-16 for |s| < 10.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W
#: |s| below which the closed forms lose digits and ``laplace`` uses :func:`quadrature`.
QUADRATURE_RADIUS = 4.0


def quadrature(velocity, s):
    """int_0^1 velocity(x) exp(-s x) dx by Gauss-Legendre, vectorised over s."""
    s = np.asarray(s, dtype=complex)
    # (elementwise product + sum: a complex-by-real matmul is several times slower here)
    return (np.exp(-s[..., None] * _GL_X) * (_GL_W * velocity(_GL_X))).sum(axis=-1)


class Profile:
    """A normalised rest-to-rest profile; subclasses give the formulas on [0, 1]."""

    name = ''
    description = ''
    # Velocity jump (unit distance per unit time) at x = 0 and at x = 1.
    start_jump = 0.0
    end_jump = 0.0
    # Position fraction held after the profile: 1 for a rest-to-rest move of the distance;
    # a profile normalised by another length (a trajectory's largest excursion) ends elsewhere.
    end = 1.0
    # Normalised times where the acceleration may jump: a plan samples its peaks there.
    breakpoints = (0.0, 1.0)

    def position(self, x):
        raise NotImplementedError

    def velocity(self, x):
        raise NotImplementedError

    def acceleration(self, x):
        raise NotImplementedError

    def integral(self, x):
        """int_0^x position, for 0 <= x <= 1."""
        raise NotImplementedError

    def _closed_laplace(self, s):
        raise NotImplementedError

    def _needs_quadrature(self, s):
        return np.abs(s) < QUADRATURE_RADIUS

    def laplace(self, s):
        """Velocity transform int_0^1 p'(x) exp(-s x) dx, incl. end steps, vectorised."""
        s = np.asarray(s, dtype=complex)
        near = self._needs_quadrature(s)
        with np.errstate(divide='ignore', invalid='ignore'):
            out = np.asarray(self._closed_laplace(np.where(near, 1.0, s)), dtype=complex)
        if np.any(near):
            out = out.copy()
            out[near] = quadrature(self.velocity, s[near])
        return out

    def sample(self, x):
        """(position, velocity, acceleration) for any x: 0 before, ``end`` after the move."""
        x = np.asarray(x, dtype=float)
        inside = (x >= 0.0) & (x < 1.0)
        xc = np.clip(x, 0.0, 1.0)
        pos = np.where(x < 0.0, 0.0, np.where(x >= 1.0, self.end, self.position(xc)))
        vel = np.where(inside, self.velocity(xc), 0.0)
        acc = np.where(inside, self.acceleration(xc), 0.0)
        return pos, vel, acc

    def running_integral(self, x):
        """int_{-inf}^x position for any x (0 before the move, grows by ``end`` per unit after)."""
        x = np.asarray(x, dtype=float)
        xc = np.clip(x, 0.0, 1.0)
        return np.where(x <= 0.0, 0.0, self.integral(xc) + self.end * np.maximum(x - 1.0, 0.0))


class Cycloid(Profile):
    """Paper eq. 7: p = x - sin(2 pi x) / (2 pi)."""

    name = 'cycloid'
    description = 'full cycloid (paper eq. 7), smooth acceleration'

    def position(self, x):
        return x - np.sin(2 * np.pi * x) / (2 * np.pi)

    def velocity(self, x):
        return 1.0 - np.cos(2 * np.pi * x)

    def acceleration(self, x):
        return 2 * np.pi * np.sin(2 * np.pi * x)

    def integral(self, x):
        return 0.5 * x ** 2 + (np.cos(2 * np.pi * x) - 1.0) / (4 * np.pi ** 2)

    def _needs_quadrature(self, s):
        return (np.abs(s) < QUADRATURE_RADIUS) | (np.abs(s * s + 4 * np.pi ** 2) < 1.0)

    def _closed_laplace(self, s):
        # (1 - e^-s) * 4 pi^2 / (s (s^2 + 4 pi^2))
        return -np.expm1(-s) * 4 * np.pi ** 2 / (s * (s * s + 4 * np.pi ** 2))


class Ramp(Profile):
    """Paper eq. 8: p = x, a velocity step at both ends."""

    name = 'ramp'
    description = 'constant velocity (paper eq. 8), velocity steps at both ends'
    start_jump = 1.0
    end_jump = -1.0

    def position(self, x):
        return np.asarray(x, dtype=float)

    def velocity(self, x):
        return np.ones_like(np.asarray(x, dtype=float))

    def acceleration(self, x):
        return np.zeros_like(np.asarray(x, dtype=float))

    def integral(self, x):
        return 0.5 * np.asarray(x, dtype=float) ** 2

    def _closed_laplace(self, s):
        return -np.expm1(-s) / s


class Poly345(Profile):
    """3-4-5 polynomial: p = 10x^3 - 15x^4 + 6x^5, zero velocity and acceleration at ends."""

    name = 'poly345'
    description = '3-4-5 polynomial, zero velocity and acceleration at both ends'

    def position(self, x):
        return x ** 3 * (10.0 - 15.0 * x + 6.0 * x * x)

    def velocity(self, x):
        return 30.0 * x * x * (1.0 - x) ** 2

    def acceleration(self, x):
        return 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x)

    def integral(self, x):
        return x ** 4 * (2.5 - 3.0 * x + x * x)

    def _closed_laplace(self, s):
        # Repeated integration by parts of 30 x^2 (1-x)^2 exp(-s x) over [0, 1].
        e = np.exp(-s)
        return 60.0 * (1.0 - e) / s ** 3 - 360.0 * (1.0 + e) / s ** 4 \
            + 720.0 * (1.0 - e) / s ** 5


PROFILES = {p.name: p for p in (Cycloid(), Poly345(), Ramp())}

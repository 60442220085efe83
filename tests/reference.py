"""Closed-form references the simulations are checked against.

All in the paper's coordinates (y up), SI units.
"""

from __future__ import annotations

import math

import numpy as np


def vacuum_position(v0: np.ndarray, g: float, t: np.ndarray) -> np.ndarray:
    """Position (N, 3) of a point mass launched at v0 from the origin without air."""
    t = np.asarray(t)[:, None]
    return v0[None, :] * t + np.array([0.0, -0.5 * g, 0.0]) * t**2


def horizontal_quadratic(u0: float, k: float, t):
    """Displacement and velocity of u' = -k u|u| from u0 (k = K/m in 1/m).

    s = sign(u0) ln(1 + k |u0| t) / k, u = u0 / (1 + k |u0| t).
    """
    t = np.asarray(t, dtype=float)
    a = abs(u0)
    if k == 0.0:
        return u0 * t, np.full_like(t, u0)
    return math.copysign(1.0, u0) * np.log1p(k * a * t) / k, u0 / (1.0 + k * a * t)


class VerticalQuadratic:
    """Vertical motion under gravity with the paper's drag v' = -g - k v|v|, from y = 0.

    Up (tan law): v = V tan(phi0 - w t), with V = sqrt(g/k), w = sqrt(g k),
    phi0 = atan(v0/V); apex at t_a = phi0 / w, height H = ln(1 + v0^2/V^2) / (2k).
    Down (tanh law): v = -V tanh(w tau), fall = ln(cosh(w tau)) / k, tau = t - t_a.
    """

    def __init__(self, v0: float, g: float, k: float) -> None:
        if v0 < 0:
            raise ValueError("the vertical reference starts going up (v0 >= 0)")
        self.v0, self.g, self.k = v0, g, k
        self.V = math.sqrt(g / k)
        self.w = math.sqrt(g * k)
        self.phi0 = math.atan(v0 / self.V)
        self.apex_time = self.phi0 / self.w
        self.apex_height = math.log1p((v0 / self.V) ** 2) / (2 * k)
        self.landing_time = self.apex_time + math.acosh(math.exp(k * self.apex_height)) / self.w

    def __call__(self, t):
        """Height (m) and vertical velocity (m/s) at times t (s)."""
        t = np.asarray(t, dtype=float)
        up = t <= self.apex_time
        phase = self.phi0 - self.w * np.where(up, t, self.apex_time)
        y_up = np.log(np.cos(phase) / math.cos(self.phi0)) / self.k
        v_up = self.V * np.tan(phase)
        tau = np.where(up, 0.0, t - self.apex_time)
        y_down = self.apex_height - np.log(np.cosh(self.w * tau)) / self.k
        v_down = -self.V * np.tanh(self.w * tau)
        return np.where(up, y_up, y_down), np.where(up, v_up, v_down)


def hroncova_gries(v0: float, theta: float, k1: float, g: float, t):
    """Hroncova & Gries' linear-drag particle (seed paper Eqs. 3.1-3.2), k1 in 1/s.

    x = v0 cos(theta) (1 - e^{-k1 t}) / k1,
    y = (g + v0 k1 sin(theta)) (1 - e^{-k1 t}) / k1^2 - g t / k1.
    """
    t = np.asarray(t, dtype=float)
    decay = -np.expm1(-k1 * t)
    return v0 * math.cos(theta) * decay / k1, (g + v0 * k1 * math.sin(theta)) * decay / k1**2 - g * t / k1


class DampedDrop:
    """A ball touching down at speed v_in on a spring-dashpot ground, no air.

    m y'' = -k y - c y' - m g from y(0) = 0, y'(0) = -v_in: an underdamped
    oscillator about y_eq = -m g / k.
    """

    def __init__(self, m: float, k: float, c: float, g: float, v_in: float) -> None:
        self.m, self.k, self.c, self.g = m, k, c, g
        self.wn = math.sqrt(k / m)
        self.zeta = c / (2 * math.sqrt(k * m))
        self.wd = self.wn * math.sqrt(1 - self.zeta**2)
        self.y_eq = -m * g / k
        self.A = -self.y_eq
        self.B = (-v_in + self.zeta * self.wn * self.A) / self.wd

    def __call__(self, t):
        """Deflection y (m) and velocity (m/s) at times t (s) after touchdown."""
        t = np.asarray(t, dtype=float)
        e = np.exp(-self.zeta * self.wn * t)
        c, s = np.cos(self.wd * t), np.sin(self.wd * t)
        y = self.y_eq + e * (self.A * c + self.B * s)
        v = e * (
            (-self.zeta * self.wn * self.A + self.wd * self.B) * c
            + (-self.zeta * self.wn * self.B - self.wd * self.A) * s
        )
        return y, v

    def normal_force(self, t):
        """Spring-dashpot force -k y - c y' (N)."""
        y, v = self(t)
        return -self.k * y - self.c * v

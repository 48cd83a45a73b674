"""Dryden turbulence (MIL-F-8785C / MIL-HDBK-1797, low-altitude model): a seeded realisation
of the gust velocity on a time grid, for a truth the learned model never saw.

The turbulence is frozen and convected past the vehicle by the mean wind: the shaping
filters run in time scaled by the airspeed V (the mean wind speed, at least 1 m/s), and
one realisation is drawn on a grid and interpolated, so that Drake's repeated
evaluations at any time see the same gusts. Components: u along the mean wind
(horizontal), v across it (horizontal), w vertical.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

FT = 0.3048  #: metres per foot
KNOT = 0.514444  #: metres per second per knot
#: Wind speed at 20 ft, W20 [kt], of the standard's intensities.
INTENSITY_W20 = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
#: The low-altitude formulas hold from 10 ft up; below, the altitude is taken as 10 ft.
MIN_ALTITUDE = 10.0 * FT


@dataclass(frozen=True)
class DrydenParameters:
    """Intensities sigma [m/s] and scale lengths L [m] of the three components."""

    sigma_u: float
    sigma_v: float
    sigma_w: float
    length_u: float
    length_v: float
    length_w: float


def dryden_low_altitude(altitude: float, intensity: str = "light") -> DrydenParameters:
    """MIL-F-8785C low-altitude Dryden parameters (h in ft in the formulas):
    L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2, sigma_w = 0.1 W20,
    sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4; h at least 10 ft."""
    if intensity not in INTENSITY_W20:
        raise ValueError(f"turbulence intensity must be one of {sorted(INTENSITY_W20)}, got "
                         f"{intensity!r}")
    if not (math.isfinite(altitude) and altitude >= 0):
        raise ValueError(f"altitude must be finite and non-negative, got {altitude!r}")
    h = max(altitude, MIN_ALTITUDE) / FT
    c = 0.177 + 0.000823 * h
    sigma_w = 0.1 * INTENSITY_W20[intensity] * KNOT
    sigma_u = sigma_w / c ** 0.4
    length_u = h / c ** 1.2 * FT
    return DrydenParameters(sigma_u, sigma_u, sigma_w, length_u, length_u, h * FT)


def dryden_transfer_functions(p: DrydenParameters, airspeed: float):
    """The shaping filters (numerator, denominator) in s of u, v, w (MIL-F-8785C):
    H_u = sigma_u sqrt(2 L_u / (pi V)) / (1 + L_u s / V),
    H_v = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) L_v s / V) / (1 + L_v s / V)^2, and H_w
    as H_v with L_w, sigma_w. Driven by white noise of unit one-sided PSD, their outputs
    have the one-sided PSDs Phi(omega) = |H(j omega)|^2 that integrate to sigma^2."""
    V = float(airspeed)
    if not V > 0:
        raise ValueError(f"airspeed must be positive, got {airspeed!r}")
    tu = p.length_u / V
    filters = [([p.sigma_u * math.sqrt(2.0 * p.length_u / (math.pi * V))], [tu, 1.0])]
    for sigma, L in ((p.sigma_v, p.length_v), (p.sigma_w, p.length_w)):
        t = L / V
        gain = sigma * math.sqrt(L / (math.pi * V))
        filters.append(([gain * math.sqrt(3.0) * t, gain], [t * t, 2.0 * t, 1.0]))
    return filters


def dryden_psd(p: DrydenParameters, airspeed: float, omega: np.ndarray) -> np.ndarray:
    """|H(j omega)|^2 of the three filters at the angular frequencies ``omega`` [rad/s]:
    (len(omega), 3), one-sided, in (m/s)^2 per rad/s."""
    from scipy import signal
    out = []
    for num, den in dryden_transfer_functions(p, airspeed):
        _, response = signal.freqs(num, den, worN=np.asarray(omega, dtype=float))
        out.append(np.abs(response) ** 2)
    return np.column_stack(out)


class DrydenGusts:
    """One seeded realisation of Dryden turbulence over [0, duration], in inertial axes.

    Args:
        mean_wind: the mean wind w_0 [m/s] (3): it sets the airspeed V = max(|w_0|, 1 m/s)
            and the u axis (its horizontal direction; +x for a calm mean wind).
        duration: time covered [s]; later times hold the last sample.
        intensity: "light", "moderate" or "severe".
        altitude: height for the scale lengths [m] (at least 10 ft is used).
        seed: seeds the white noise.
        sample_period: the grid [s]; the filters are discretised on it (bilinear).
    """

    def __init__(self, mean_wind, duration: float, intensity: str = "light",
                 altitude: float = MIN_ALTITUDE, seed: int = 0, sample_period: float = 0.01):
        from scipy import signal
        w0 = np.asarray(mean_wind, dtype=float).reshape(3)
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be positive, got {duration!r}")
        if not sample_period > 0:
            raise ValueError(f"sample_period must be positive, got {sample_period!r}")
        self.parameters = dryden_low_altitude(altitude, intensity)
        self.airspeed = max(float(np.linalg.norm(w0)), 1.0)
        horizontal = np.array([w0[0], w0[1], 0.0])
        u = horizontal / np.linalg.norm(horizontal) if np.linalg.norm(horizontal) > 1e-9 \
            else np.array([1.0, 0.0, 0.0])
        self.axes = np.column_stack([u, np.cross([0.0, 0.0, 1.0], u), [0.0, 0.0, 1.0]])
        p = self.parameters
        # Warm up the filters for five of their longest time constants, then keep the grid.
        warm = int(math.ceil(5.0 * max(p.length_u, p.length_v, p.length_w) / self.airspeed
                             / sample_period))
        n = int(math.ceil(duration / sample_period)) + 1
        rng = np.random.default_rng((int(seed), 1797))
        # Discrete white noise of variance pi / dt has a unit one-sided PSD up to pi / dt.
        noise = rng.standard_normal((warm + n, 3)) * math.sqrt(math.pi / sample_period)
        body = np.empty((warm + n, 3))
        for i, (num, den) in enumerate(dryden_transfer_functions(p, self.airspeed)):
            numd, dend, _ = signal.cont2discrete((num, den), sample_period, method="bilinear")
            body[:, i] = signal.lfilter(np.ravel(numd), dend, noise[:, i])
        self.times = sample_period * np.arange(n)
        self.components = body[warm:]  # (n, 3): u, v, w
        self.samples = self.components @ self.axes.T  # inertial

    def velocity(self, t: float) -> np.ndarray:
        """The gust velocity at time ``t`` [m/s], inertial, linearly interpolated."""
        return np.array([np.interp(t, self.times, self.samples[:, i]) for i in range(3)])

"""Radar parameters, radar equation and thermal noise."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..constants import C0, K_BOLTZMANN
from .waveform import LFMPulse


def db_to_lin(x_db):
    """Power ratio from dB."""
    return 10.0 ** (x_db / 10.0)


@dataclass(frozen=True)
class Radar:
    """Monostatic pulsed LFM radar. SI units; gains and losses as linear power ratios.

    position [m] (earth, shape [3]); carrier [Hz]; bandwidth [Hz]; prf [Hz]; pulse_width [s]; fs complex sampling
    rate [Hz]; peak_power [W]; gain (antenna, one way) [-]; losses (system, two way) [-]; noise_figure [-];
    temperature [K]; window: range-sidelobe taper; edge_fraction: transmit rise/fall; floor_db: direct-synthesis
    sidelobe floor.
    """

    position: tuple[float, float, float] = (0.0, 0.0, 20.0)
    carrier: float = 3.0e9
    bandwidth: float = 100.0e6
    prf: float = 500.0
    pulse_width: float = 10.0e-6
    fs: float = 120.0e6
    peak_power: float = 1000.0
    gain: float = 1000.0
    losses: float = 2.0
    noise_figure: float = 2.0
    temperature: float = 290.0
    window: str = "hann"
    edge_fraction: float = 0.05
    floor_db: float = -70.0

    @property
    def wavelength(self):
        """lambda = c / f_c [m]."""
        return C0 / self.carrier

    @cached_property
    def pulse(self):
        return LFMPulse(self.bandwidth, self.pulse_width, self.fs, self.window, self.edge_fraction, self.floor_db)

    @property
    def amplitude_factor(self):
        """sqrt(P_t) G / sqrt(L) [sqrt(W)]: multiplies a path's propagation gain to give the echo amplitude."""
        return math.sqrt(self.peak_power) * self.gain / math.sqrt(self.losses)

    def received_power(self, rcs, rng):
        """Radar equation P_r = P_t G^2 lambda^2 sigma / ((4 pi)^3 R^4 L) [W]; ``rcs`` [m^2], ``rng`` R [m]."""
        return (self.peak_power * self.gain**2 * self.wavelength**2 * np.asarray(rcs)
                / ((4 * math.pi) ** 3 * np.asarray(rng, dtype=float) ** 4 * self.losses))

    @property
    def noise_power(self):
        """Thermal noise power per complex raw sample k T F f_s [W] (noise bandwidth = complex sampling rate)."""
        return K_BOLTZMANN * self.temperature * self.noise_figure * self.fs

    def compressed_snr(self, rcs, rng):
        """SNR of a point scatterer at the compressed peak [-]: P_r / (k T F f_s) times the processing gain."""
        return self.received_power(rcs, rng) / self.noise_power * self.pulse.processing_gain

    @property
    def range_resolution(self):
        """Nominal range resolution c / (2 B) [m]."""
        return C0 / (2 * self.bandwidth)

    @property
    def bin_spacing(self):
        """Range-bin spacing c / (2 f_s) [m]."""
        return C0 / (2 * self.fs)

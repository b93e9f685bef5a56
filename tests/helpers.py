"""Shared test helpers: hand-made motion series and a small radar."""

import numpy as np

from shipsim.motion.synthesis import MotionSeries
from shipsim.radar.radar import Radar


def sinusoidal_motion(t, dof_index, amp, omega, phase=0.0):
    """MotionSeries with one DOF = amp sin(omega t + phase) and its exact rates."""
    d = np.zeros((6, t.size))
    v = np.zeros((6, t.size))
    a = np.zeros((6, t.size))
    d[dof_index] = amp * np.sin(omega * t + phase)
    v[dof_index] = amp * omega * np.cos(omega * t + phase)
    a[dof_index] = -amp * omega**2 * np.sin(omega * t + phase)
    return MotionSeries(t, d, v, a, ("roll",))


def still_motion(t):
    z = np.zeros((6, t.size))
    return MotionSeries(t, z, z.copy(), z.copy(), ())


def small_radar(**kw):
    base = dict(position=(0.0, 0.0, 20.0), carrier=3e9, bandwidth=100e6, prf=500.0, pulse_width=10e-6, fs=120e6)
    base.update(kw)
    return Radar(**base)


def quick_config(base, **over):
    """Resolved config from a small base mapping with per-section overrides (dicts merge into sections)."""
    from shipsim import config

    d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
    for k, v in over.items():
        if isinstance(v, dict):
            d.setdefault(k, {}).update(v)
        else:
            d[k] = v
    return config.resolve(d)


def run_yaml(folder, text, name):
    """``shipsim run`` of the scenario ``text`` (YAML, its ``name:`` = ``name``) written into ``folder``, quietly;
    returns the result file's path (``folder/r/name.nc``)."""
    from shipsim.cli import main

    y = folder / f"{name}.yaml"
    y.write_text(text)
    assert main(["run", str(y), "--out", str(folder / "r"), "--quiet"]) == 0
    return folder / "r" / f"{name}.nc"

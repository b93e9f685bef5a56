"""When to trace: the re-trace scheduler of ray-traced backends, pure numpy (no ray tracer needed to test it).

Between traces a backend reuses the traced path set and interpolates gains, while every pulse's lengths and Doppler
are exact. A pulse is traced again when the path set may have changed; see :func:`trace_plan`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..choices import RETRACE_MODES


@dataclass(frozen=True)
class RetracePolicy:
    """``mode``: 'every', 'fixed' or 'adaptive'; ``every`` pulses between traces (fixed); adaptive thresholds:
    ``angle`` [rad] of the pose's rotation since the last trace, ``translation`` [m] of its reference point,
    ``max_interval`` [pulses]; ``margin`` [m] widening of the target box for the visibility classes."""

    mode: str = "adaptive"
    every: int = 10
    angle: float = math.radians(1.0)
    translation: float = 2.0
    max_interval: int = 100
    margin: float = 0.5

    def __post_init__(self):
        if self.mode not in RETRACE_MODES:
            raise ValueError(f"mode: must be one of {list(RETRACE_MODES)}, got {self.mode!r}")
        if int(self.every) < 1 or int(self.max_interval) < 1:
            raise ValueError(f"every, max_interval: must be >= 1, got {self.every!r}, {self.max_interval!r}")


def visibility_classes(positions, reference, rotation, radar_position, box_centre, half_extents, margin):
    """Visibility class of every point on every pulse [P, N] int: 0 below the sea (z < 0); 1 its flat-sea
    reflection point (where the ray to the radar's image meets z = 0) lies inside the target's body box widened by
    ``margin`` (a ray tracer that skips its own target there loses the sea-bounce paths); 2 clear.

    ``positions`` [P, N, 3] [m]; ``reference`` [P, 3] [m]; ``rotation`` [P, 3, 3]; ``radar_position`` [3] [m];
    ``box_centre`` [3] and ``half_extents`` [3] [m] of the body-frame box."""
    from .base import SeaSurface

    z = positions[..., 2]
    spec = SeaSurface.specular_point(np.asarray(radar_position, float), positions)
    c = reference + np.einsum("pij,j->pi", rotation, np.asarray(box_centre, float))
    loc = np.einsum("pni,pij->pnj", spec - c[:, None, :], rotation)
    inside = np.all(np.abs(loc) <= np.asarray(half_extents, float)[None, None, :] + margin, axis=2)
    return np.where(z < 0, 0, np.where(inside, 1, 2))


def trace_plan(policy, reference, rotation, classes=None):
    """Which pulses of a block to trace [P] bool.

    Always the first and last pulse. 'every': all; 'fixed': every ``policy.every``-th; 'adaptive': a pulse whose
    rotation relative to the last traced pose exceeds ``policy.angle`` (the angle of R_last^T R_p), whose reference
    point moved more than ``policy.translation``, that is ``policy.max_interval`` pulses after the last trace, or
    where any point's visibility class (``classes`` [P, N], :func:`visibility_classes`) differs from the last
    traced pulse's. ``reference`` [P, 3] [m]; ``rotation`` [P, 3, 3]."""
    npul = reference.shape[0]
    plan = np.zeros(npul, bool)
    if policy.mode == "every" or npul <= 2:
        plan[:] = True
        return plan
    plan[0] = plan[-1] = True
    if policy.mode == "fixed":
        plan[:: int(policy.every)] = True
        return plan
    last = 0
    cls_last = None if classes is None else classes[0]
    for p in range(1, npul):
        tr = np.einsum("ij,ij->", rotation[last], rotation[p])  # trace(R_last^T R_p)
        ang = math.acos(max(-1.0, min(1.0, (tr - 1.0) / 2.0)))
        moved = float(np.linalg.norm(reference[p] - reference[last]))
        changed = cls_last is not None and bool(np.any(classes[p] != cls_last))
        if ang > policy.angle or moved > policy.translation or p - last >= policy.max_interval or changed:
            plan[p] = True
            last = p
            cls_last = None if classes is None else classes[p]
    return plan


def direction_plan(directions, angle, max_interval):
    """Which pulses to re-cast [P] bool, from the body-frame unit directions towards the sources
    ``directions`` [P, S, 3]: the first pulse, and a pulse where any direction has turned by more than ``angle``
    [rad] from the last cast's (0: every pulse), or ``max_interval`` pulses after it. Occlusion within a rigid
    body depends on the pose only through these directions (a rotation about the line of sight changes none)."""
    npul = directions.shape[0]
    plan = np.zeros(npul, bool)
    if npul == 0:
        return plan
    if angle <= 0:
        plan[:] = True
        return plan
    plan[0] = True
    cos_a = math.cos(angle)
    last = 0
    for p in range(1, npul):
        c = np.einsum("si,si->s", directions[p], directions[last])
        if np.any(c < cos_a) or p - last >= max_interval:
            plan[p] = True
            last = p
    return plan

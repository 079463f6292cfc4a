"""Coincidences of mesh harmonics with natural frequencies (the lines of a Campbell diagram).

Harmonic ``h`` of mesh ``m`` runs at ``h * order_m * w / (2 pi)`` Hz at the input speed ``w``
(rad/s), with ``order_m`` = mesh cycles per input revolution (exact, from the tooth counts).
It meets a natural frequency ``f`` at the input speed ``w = 2 pi f / (h * order_m)``.
"""
from __future__ import annotations

import math

from geardyn.core.model import GearTrain


def coincidence_speed(train: GearTrain, mesh: str, harmonic: int, frequency_hz: float) -> float:
    """Input speed (rad/s) at which harmonic ``harmonic`` of ``mesh`` equals ``frequency_hz``.

    Parameters
    ----------
    train : GearTrain
        The model (tooth counts give the mesh order).
    mesh : str
        Mesh name.
    harmonic : int
        Harmonic number, >= 1.
    frequency_hz : float
        Natural frequency (Hz).

    Returns
    -------
    float
        Input speed in rad/s.
    """
    if harmonic < 1:
        raise ValueError(f"harmonic must be >= 1, got {harmonic}")
    return 2.0 * math.pi * frequency_hz / (harmonic * float(train.mesh_order(mesh)))


def coincidences(train: GearTrain, frequencies_hz, harmonics=(1, 2, 3), w_min: float = 0.0,
                 w_max: float = math.inf) -> list[dict]:
    """Every (mode, mesh, harmonic) coincidence with its input speed, inside [w_min, w_max] rad/s.

    Parameters
    ----------
    train : GearTrain
        The model.
    frequencies_hz : sequence of float
        Natural frequencies (Hz), mode 1 first; zero (rigid-body) entries are skipped.
    harmonics : sequence of int
        Mesh harmonics to consider.
    w_min, w_max : float
        Input-speed range (rad/s).

    Returns
    -------
    list of dict
        ``mode`` (1-based), ``frequency_Hz``, ``mesh``, ``harmonic``, ``speed_rad_s``, sorted by speed.
    """
    out = []
    for k, f in enumerate(frequencies_hz):
        if not f > 0:
            continue
        for m in train.meshes:
            for h in harmonics:
                w = coincidence_speed(train, m, h, float(f))
                if w_min <= w <= w_max:
                    out.append({"mode": k + 1, "frequency_Hz": float(f), "mesh": m, "harmonic": int(h),
                                "speed_rad_s": w})
    return sorted(out, key=lambda c: c["speed_rad_s"])

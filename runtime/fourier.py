"""The Fourier series of a uniformly sampled periodic signal: one implementation for the whole project.

NumPy only (no CasADi, no SymPy, no other geardyn module), so any layer may import it.
"""
from __future__ import annotations

import numpy as np


def fourier_coefficients(values, orders) -> tuple[float, list[complex | None]]:
    """Mean and complex harmonic coefficients of one period sampled at N equally spaced points.

    ``values[j] = v(j T / N)``, ``j = 0 .. N-1`` (the endpoint, a repeat of the start, excluded).
    With ``C_k = 2 c_k`` and ``c = rfft(values) / N``::

        v(t) = mean + sum_k Re(C_k exp(2 pi i k t / T))
             = mean + sum_k |C_k| cos(2 pi k t / T + arg C_k)
             = mean + sum_k [Re(C_k) cos(2 pi k t / T) - Im(C_k) sin(2 pi k t / T)]

    exactly for a trigonometric polynomial of orders below N/2.

    Parameters
    ----------
    values : array_like, shape (N,)
        The samples (any unit).
    orders : iterable of int
        Harmonic orders k >= 1 (cycles per period).

    Returns
    -------
    mean : float
        ``c_0`` (the unit of `values`).
    coefficients : list of complex or None
        ``C_k`` per order (the unit of `values`); None for an order at or above the Nyquist
        order N/2 of the grid, which the samples cannot resolve.
    """
    v = np.asarray(values, dtype=float)
    if v.ndim != 1 or v.size == 0:
        raise ValueError(f"fourier_coefficients needs a non-empty 1-D array of samples, got shape {v.shape}")
    N = v.size
    c = np.fft.rfft(v) / N
    out = []
    for k in orders:
        k = int(k)
        if k < 1:
            raise ValueError(f"harmonic order {k}: orders start at 1 (the mean is returned separately)")
        out.append(complex(2.0 * c[k]) if 2 * k < N else None)
    return float(c[0].real), out

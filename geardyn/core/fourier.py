"""Fourier orders of equally spaced periodic samples, rounded reproducibly (one implementation)."""
from __future__ import annotations

import numpy as np

from . import reproducible
from .model import Harmonic


def fourier_fit(values, n_harmonics: int, phase: float):
    """Mean and cos harmonics (order, amplitude, phase + order*phase shift) of equally spaced periodic samples.

    The FFT's coefficients are rounded reproducibly (:func:`geardyn.core.reproducible.fourier_coefficients`).

    Parameters
    ----------
    values : array_like
        One period of samples at equally spaced phases 2 pi i / N.
    n_harmonics : int
        Orders kept (below the Nyquist order).
    phase : float
        Phase shift (rad) of the whole curve: order n gets n * phase added.

    Returns
    -------
    mean : float
    harmonics : tuple of Harmonic
        Orders 1 .. n_harmonics, trig "cos".
    """
    v = np.asarray(values, float)
    if 2 * n_harmonics >= v.size:
        raise ValueError(f"{n_harmonics} harmonics need more than {2 * n_harmonics} samples (Nyquist)")
    c = np.fft.rfft(v) / v.size
    mean, pairs = reproducible.fourier_coefficients(complex(c[0]), [complex(x) for x in c[1:n_harmonics + 1]])
    harm = tuple(Harmonic(n, a, ph + n * phase, "cos") for n, (a, ph) in enumerate(pairs, start=1))
    return mean, harm

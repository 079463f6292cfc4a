"""Spectra of the dynamic mesh forces with the mesh frequencies, harmonics and sidebands marked."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .dynamics import Response

if TYPE_CHECKING:  # annotations only
    from geardyn.core.model import GearTrain

    from .generated_model import GeneratedModel


@dataclass
class Spectrum:
    """Single-sided amplitude spectrum of one mesh's dynamic force.

    Attributes
    ----------
    frequency_hz : numpy.ndarray
        Frequencies (Hz) of the FFT bins.
    amplitude : numpy.ndarray
        Amplitude (N) of the fluctuation F - mean(F) in each bin.
    mesh : str
        Mesh name.
    marks : list of dict
        Lines to mark, ``{"label", "frequency_Hz", "kind"}`` with kind ``mesh``, ``harmonic`` or
        ``sideband`` (see :func:`mesh_lines`).
    window : str
        ``"rectangular"`` (exact lines of a periodic steady state) or ``"hann"``.
    """

    frequency_hz: np.ndarray
    amplitude: np.ndarray  # single-sided amplitude (N) of the fluctuation F - mean
    mesh: str
    marks: list  # [{"label", "frequency_Hz", "kind": mesh|harmonic|sideband}]
    window: str


def mesh_lines(train: GearTrain, speed: float, n_harmonics: int = 4, sidebands: int = 2,
               f_max: float | None = None) -> list[dict]:
    """Mesh frequencies, their harmonics, and sidebands k*f_mi +- j*f_rot (shaft rotation of that mesh's pinion).

    Parameters
    ----------
    train : GearTrain
        The model.
    speed : float
        Input speed (rad/s).
    n_harmonics : int
        Harmonics k = 1..n_harmonics of every mesh frequency.
    sidebands : int
        Sidebands j = 1..sidebands on each side of every harmonic.
    f_max : float, optional
        Keep only lines in (0, f_max] (Hz).

    Returns
    -------
    list of dict
        ``{"label", "frequency_Hz", "kind"}`` per line; kind is ``mesh``, ``harmonic`` or
        ``sideband`` (the first-order combinations of two meshes count as sidebands).
    """
    ratios = train.speed_ratios()
    marks = []
    for m in train.meshes:
        fm = train.mesh_frequency(m, speed)
        fr = float(ratios[train.meshes[m].pinion]) * speed / (2 * math.pi)
        for k in range(1, n_harmonics + 1):
            marks.append({"label": f"{k} f_{m}" if k > 1 else f"f_{m}", "frequency_Hz": k * fm, "kind": "mesh" if k == 1 else "harmonic"})
            for j in range(1, sidebands + 1):
                for sgn in (-1, 1):
                    marks.append({"label": f"{k} f_{m} {'+' if sgn > 0 else '-'} {j} f_r", "frequency_Hz": k * fm + sgn * j * fr,
                                  "kind": "sideband"})
    # combination lines of the two meshes (first order)
    ms = list(train.meshes)
    for a in range(len(ms)):
        for b in range(a + 1, len(ms)):
            fa, fb = train.mesh_frequency(ms[a], speed), train.mesh_frequency(ms[b], speed)
            for sgn in (-1, 1):
                marks.append({"label": f"f_{ms[a]} {'+' if sgn > 0 else '-'} f_{ms[b]}", "frequency_Hz": abs(fa + sgn * fb),
                              "kind": "sideband"})
    if f_max is not None:
        marks = [mk for mk in marks if 0 < mk["frequency_Hz"] <= f_max]
    return marks


def mesh_force_spectrum(res: Response, mesh: str, gm: GeneratedModel | None = None, window: str = "auto",
                        n_harmonics: int = 4) -> Spectrum:
    """Single-sided amplitude spectrum of F - mean(F).

    A steady-state response over the whole common period (``res.steady``) is
    periodic on its grid: a rectangular window then gives exact lines.  Otherwise a
    Hann window (amplitude-corrected) is used.

    Parameters
    ----------
    res : Response
        A time history on a uniform grid of step ``res.h`` (s).
    mesh : str
        Mesh whose force is analysed.
    gm : GeneratedModel, optional
        The model, to mark its mesh lines (:func:`mesh_lines`); without it no lines are marked.
    window : str
        ``"auto"`` (rectangular for a steady state, else Hann), ``"hann"`` or anything else for
        rectangular.
    n_harmonics : int
        Harmonics of each mesh frequency to mark.

    Returns
    -------
    Spectrum
        Amplitudes in N, frequencies in Hz.
    """
    f = res.mesh_force(mesh)
    if res.steady:
        f = f[:-1]  # the last sample repeats the first
    f = f - f.mean()
    N = f.size
    use_hann = (window == "hann") or (window == "auto" and not res.steady)
    wv = np.hanning(N) if use_hann else np.ones(N)
    X = np.fft.rfft(f * wv) / wv.sum()
    amp = 2 * np.abs(X)
    amp[0] /= 2
    fr = np.fft.rfftfreq(N, res.h)
    marks = mesh_lines(gm.train, res.speed, n_harmonics, f_max=fr[-1]) if gm is not None else []
    return Spectrum(fr, amp, mesh, marks, "hann" if use_hann else "rectangular")


def line_amplitude(spec: Spectrum, f: float) -> float:
    """Amplitude of the spectral line nearest to a frequency.

    Parameters
    ----------
    spec : Spectrum
        The spectrum.
    f : float
        Frequency (Hz).

    Returns
    -------
    float
        The largest amplitude (N) of the bin nearest to ``f`` and its two neighbours (a line
        between two bins, or leaking into a neighbour, is still found).
    """
    i = int(np.argmin(np.abs(spec.frequency_hz - f)))
    lo, hi = max(0, i - 1), min(spec.amplitude.size, i + 2)
    return float(spec.amplitude[lo:hi].max())

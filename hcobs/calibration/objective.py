"""The spectral objective (Eq. 9): model spectra of a population and their misfit to a record.

Sampling at ``fs`` adds the images ``Ŷ(f − m fs)`` of the model's continuous
spectrum (:mod:`hcobs.calibration.response`): their powers are added for
``|m| ≤ alias_terms`` (the expectation over the unknown sub-sample time of the
hump; the coherent cross terms depend on that time and are left out — for the
paper's case they move J at the truth by ~1e-4). Then, over the bins of the
measured spectra (:mod:`hcobs.calibration.spectra`)::

    norm="l1":  J = sqrt(Σ_f |Ŝacc − Sacc| / Σ_f Sacc) + sqrt(Σ_f |Ŝgyro − Sgyro| / Σ_f Sgyro)
    norm="l2":  J = sqrt(Σ_f (Ŝacc − Sacc)² / Σ_f Sacc²) + sqrt(Σ_f (Ŝgyro − Sgyro)² / Σ_f Sgyro²)

*Which norm.* The paper's extracted Eq. 9 reads ``sqrt(∫{Ŝ − S} df / ∫ S df)`` per
channel: the difference has lost an operator that makes it a misfit. One reading
is the relative L2 misfit (both the difference and the denominator squared). The
default here is L1 (an absolute value lost), for two reasons: (1) the denominator
``∫ S df`` carries no exponent, and in the same extraction the squares of Eq. 60
survive as a "2" while Eq. 9 has none anywhere; (2) with L1 the paper's GA alone
(Table 5, 5 drives x 3 runs, smallest J kept) reproduced Table 6's "most errors
below 10 %" at each of the 4 seeds tried, with L2 at 3 of them (numbers in
:mod:`hcobs.calibration.search`). ``norm="l2"`` (``--objective-norm l2``) keeps
the L2 reading. L1 weighs every bin by its absolute misfit, so the axle-hop band
(8–10 Hz), small in power next to the body modes, counts for more than under L2,
which is dominated by the 1–1.5 Hz body peaks (the axle-hop frequencies are what
sets mf against ktf and mr against ktr). J at the truth is not 0 for a simulated
record: the simulator samples the hump every 1 cm, the model uses its exact
transform, a ~0.2 % relative misfit per channel: J ≈ 0.004 (L2), ≈ 0.09 (L1, whose
square root magnifies small misfits). See docs/method.md for the method.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from hcobs.calibration.hump import Hump
from hcobs.calibration.parameters import unknown_columns
from hcobs.calibration.response import (
    lever_arms,
    response_polynomials,
    signed_powers,
)
from hcobs.calibration.spectra import MeasuredSpectra, smooth_bins

__all__ = ["misfit_from_residuals", "model_spectra", "objective", "spectral_residuals"]


#: Individuals x frequencies per block of the spectra: the temporaries stay in cache, and the
#: polynomial evaluations stay small matrix products (larger ones go multi-threaded in BLAS,
#: which on a busy 2-core machine was up to 40 times slower). 24 individuals of 600 points
#: took 0.7 of the time of 12 (3 images of 200 bins; 36 000 points took 4 times as long).
_BLOCK_POINTS = 14400


def model_spectra(
    params,
    measured: MeasuredSpectra,
    *,
    total_mass_kg: float,
    wheelbase_m: float,
    location_m: float,
    hump: Hump,
):
    """Model energy spectra of a population at the bins of a measured record.

    ``Ŝ(f) = Σ_{|m| ≤ alias_terms} |Ŷ(f − m fs)|²`` (see the module docstring),
    smoothed like the measurement. Powers only: ``|Ŷ|² = |H|² |Yh|²``, so the hump's
    phase never enters. The transfer functions are each individual's polynomials
    (:func:`~hcobs.calibration.response.response_polynomials`), evaluated by small
    matrix products. The bins and their images lie on the lattice ``K Δf``
    (``Δf = fs / n_fft``, integer ``K``), so the delay ``e^{−jωL/V}`` and the
    hump's ``cos(κℓ/2)`` are powers of one phasor per individual (no cosine per
    point). For the half-sine hump the weight of every point is one fraction,
    ``4 (h p)² V² cos²(ωℓ/2V) / ((p² V² − ω²)² |Δ|²)`` (:func:`_half_sine_weight`);
    other shapes use :meth:`~hcobs.calibration.hump.Hump.energy`. The population is
    processed in blocks of about :data:`_BLOCK_POINTS` points, every temporary
    written in place; no Python work per individual or frequency. Equal to the plain
    4×4 solve to ~3e-11 relative (tests, ``analysis/bench_calibration.py``).

    Parameters
    ----------
    params : ndarray of shape (n, 11)
    measured : MeasuredSpectra

    Returns
    -------
    acc, gyro : ndarray of shape (n, n_f)
    """
    c = unknown_columns(params)
    n, n_f = c["V"].shape[0], measured.frequency_hz.size
    first = round(measured.frequency_hz[0] * measured.n_fft / measured.sample_rate_hz)
    step_radps = 2 * np.pi * measured.sample_rate_hz / measured.n_fft
    lattice = _lattice(first, n_f, measured.n_fft, measured.options.alias_terms, step_radps)
    arms = lever_arms(c["Lf"], float(wheelbase_m) - c["Lf"])
    coefficients = response_polynomials(c, arms, total_mass_kg=total_mass_kg, location_m=location_m)
    sa, sg = np.empty((n, n_f)), np.empty((n, n_f))
    rows = max(1, _BLOCK_POINTS // lattice.w.size)
    # the polynomial values of a block (2 x 5 rows per individual) are reused from block to
    # block: a fresh array of that size is mapped and zero-filled by the system on every
    # allocation, which took ten times as long as the two products that fill it
    values = np.empty((2, 5 * min(rows, n), lattice.w.size))
    for lo in range(0, n, rows):
        block = slice(lo, lo + rows)
        _block_powers(
            coefficients[block],
            c["V"][block],
            lattice,
            values,
            out=(sa[block], sg[block]),
            wheelbase_m=wheelbase_m,
            hump=hump,
        )
    if measured.options.estimator == "smoothed":
        sa = smooth_bins(sa, measured.options.smoothing_bins)
        sg = smooth_bins(sg, measured.options.smoothing_bins)
    return sa, sg


@dataclass(frozen=True, eq=False)
class _Lattice:
    """The bins and their images on the lattice ``K Δf`` (``f − m fs = K fs / n_fft``).

    ``starts``: the first lattice index of every image (``m = −alias_terms …
    alias_terms``, each the band's ``n_f`` contiguous bins); ``w``: the angular
    frequencies ``K Δω``; ``even``, ``odd``: the rows of their
    :func:`~hcobs.calibration.response.signed_powers` that give the real and the
    imaginary parts; ``w_squared``: ``ω²``; ``step_radps``: ``Δω``.
    """

    starts: np.ndarray
    w: np.ndarray
    even: np.ndarray
    odd: np.ndarray
    w_squared: np.ndarray
    step_radps: float
    n_f: int


@functools.lru_cache(maxsize=8)
def _lattice(first: int, n_f: int, n_fft: int, alias_terms: int, step_radps: float) -> _Lattice:
    """The :class:`_Lattice` of a record; cached, as every evaluation of one record uses it."""
    starts = first - np.arange(-alias_terms, alias_terms + 1) * n_fft
    w = step_radps * (starts[:, None] + np.arange(n_f)[None, :]).ravel()
    powers = signed_powers(w)
    arrays = (
        starts.astype(float),
        w,
        np.ascontiguousarray(powers[0::2]),
        np.ascontiguousarray(powers[1::2]),
        w * w,
    )
    for array in arrays:
        array.flags.writeable = False
    return _Lattice(*arrays, step_radps=step_radps, n_f=n_f)


def _lattice_phasor(angle_per_bin, lattice: _Lattice, *, imaginary: bool = True):
    """Real and imaginary parts of ``e^{−j a K}`` on the lattice, one row per ``a``.

    ``a`` of shape (n, 1); returns two C-ordered arrays of shape (n, n_images * n_f)
    (the imaginary one ``None`` unless asked for). The start of every image
    exactly, the steps within an image as a cumulative product (relative error ~ n_f
    ulp, ~1e-13 for 200 bins), combined by the complex product written out in real
    arithmetic (contiguous arrays: the numerators read them eight times).
    """
    n, n_f = angle_per_bin.shape[0], lattice.n_f
    steps = np.empty((n, n_f), dtype=complex)
    steps[:, :1] = 1.0
    steps[:, 1:] = np.exp(-1j * angle_per_bin)
    np.cumprod(steps, axis=1, out=steps)
    starts = np.exp(-1j * angle_per_bin * lattice.starts[None, :])[:, :, None]
    s_re, s_im = starts.real, starts.imag
    t_re, t_im = steps.real[:, None, :], steps.imag[:, None, :]
    shape = (n, lattice.starts.size, n_f)
    product, temporary = np.empty(shape), np.empty(shape)
    re = np.multiply(s_re, t_re, out=product)
    re -= np.multiply(s_im, t_im, out=temporary)
    im = None
    if imaginary:
        im = np.multiply(s_re, t_im, out=temporary)
        im += s_im * t_re
        im = im.reshape(n, -1)
    return re.reshape(n, -1), im


def _block_powers(coefficients, V, lattice: _Lattice, values, *, out, wheelbase_m, hump) -> None:
    """``Σ_m |acc|²`` and ``Σ_m |gyro|²`` over the images for one block of individuals.

    ``coefficients`` (k, 5, 13) of :func:`response_polynomials`, ``V`` (k, 1); the
    polynomials' real and imaginary parts are written into ``values`` (2, ≥ 5k,
    n_points), the sums into ``out`` (two arrays of shape (k, n_f)). Every other
    temporary is a contiguous (k, n_points) array written in place.
    """
    k, size, n_f = V.shape[0], lattice.w.size, lattice.n_f
    real, imag = (
        np.matmul(coefficients[..., part].reshape(5 * k, -1), powers, out=values[i, : 5 * k])
        for i, (part, powers) in enumerate(
            ((slice(0, None, 2), lattice.even), (slice(1, None, 2), lattice.odd))
        )
    )
    real, imag = real.reshape(k, 5, size), imag.reshape(k, 5, size)
    er, ei = _lattice_phasor(lattice.step_radps * float(wheelbase_m) / V, lattice)
    weight, scale = _weight(hump, V, real[:, 0], imag[:, 0], lattice)
    re, im, temporary = np.empty((k, size)), np.empty((k, size)), np.empty((k, size))
    for (front, back), target in zip(((1, 2), (3, 4)), out):  # acc, gyro: front + rear e^{−jωL/V}
        np.multiply(real[:, back], er, out=re)
        re -= np.multiply(imag[:, back], ei, out=temporary)
        re += real[:, front]
        np.multiply(real[:, back], ei, out=im)
        im += np.multiply(imag[:, back], er, out=temporary)
        im += imag[:, front]
        re *= re
        im *= im
        re += im
        re *= weight
        np.sum(re.reshape(k, -1, n_f), axis=1, out=target)
        target *= scale


def _weight(hump: Hump, V, delta_real, delta_imag, lattice: _Lattice):
    """``|Yh|² / (V² |Δ|²)`` at every point, as ``weight * scale`` (scale of shape (k, 1)).

    The half-sine by :func:`_half_sine_weight`, except for an individual whose hump
    resonance ``ω = pV`` lies within 1e-8 of a lattice point (``0/0`` there: the
    limit is needed); those and other shapes by ``Hump.energy(ω/V) / (V² |Δ|²)``.
    """
    delta = np.multiply(delta_real, delta_real)
    delta += np.multiply(delta_imag, delta_imag)
    if hump.shape != "half-sine":
        return hump.energy(lattice.w / V) / ((V * V) * delta), np.ones_like(V)
    weight, scale = _half_sine_weight(hump, V, delta, lattice)
    lattice_units = (math.pi / hump.length_m) * V[:, 0] / lattice.step_radps
    near = np.abs(np.rint(lattice_units) - lattice_units) < 1e-8 * lattice_units
    if np.any(near):
        Vn = V[near]
        phase = _lattice_phasor(lattice.step_radps * hump.length_m / Vn, lattice)
        phasor = phase[0] + 1j * phase[1]
        weight[near] = hump.energy(lattice.w / Vn, phasor) / ((Vn * Vn) * delta[near])
        scale[near] = 1.0
    return weight, scale


def _half_sine_weight(hump: Hump, V, delta, lattice: _Lattice):
    """``cos²(ωℓ/2V) / ((p²V² − ω²)² |Δ|²)`` and ``4 (h p)² V²``, ``p = π/ℓ``.

    :meth:`Hump.energy` of the half-sine at ``κ = ω/V`` divided by ``V² |Δ|²``:
    ``|1 + e^{−jκℓ}|² = 4 cos²(κℓ/2)`` and ``(p² − κ²)² = (p²V² − ω²)² / V⁴``. The
    half-angle cosine keeps its precision near the zeros of ``1 + e^{−jκℓ}`` (as the
    sine does in ``Hump.energy``); ``ω²`` is the lattice's, so ``p²V² − ω²`` rounds
    like ``p² − κ²``. Returns a new array (k, n_points) and the scale (k, 1).
    """
    p = math.pi / hump.length_m
    half, _ = _lattice_phasor(
        0.5 * lattice.step_radps * hump.length_m / V, lattice, imaginary=False
    )
    weight = np.subtract((p * V) ** 2, lattice.w_squared)
    with np.errstate(divide="ignore", invalid="ignore"):  # 0/0 only on rows _weight replaces
        np.divide(half, weight, out=weight)
    weight *= weight
    weight /= delta
    return weight, 4.0 * (hump.height_m * p) ** 2 * (V * V)


def _residuals(sa, sg, measured: MeasuredSpectra) -> np.ndarray:
    """Per-bin residuals of both channels, normalised so that Eq. 9 is a norm of each half.

    ``r = (Ŝ − S) / Σ S`` (l1: the channel's misfit is ``sqrt(Σ|r|)``) or
    ``(Ŝ − S) / sqrt(Σ S²)`` (l2: ``sqrt(Σ r²)``); acc bins first, then gyro.
    """
    out = []
    for model, data in ((sa, measured.acc), (sg, measured.gyro)):
        scale = np.sum(data) if measured.options.norm == "l1" else np.sqrt(np.sum(data**2))
        out.append((model - data) / scale)
    return np.concatenate(out, axis=-1)


def misfit_from_residuals(r: np.ndarray, norm: str) -> np.ndarray:
    """Eq. 9 from :func:`spectral_residuals` (last axis: the acc bins, then the gyro bins)."""
    acc, gyro = np.split(r, 2, axis=-1)
    if norm == "l1":
        return np.sqrt(np.sum(np.abs(acc), axis=-1)) + np.sqrt(np.sum(np.abs(gyro), axis=-1))
    return np.sqrt(np.sum(acc**2, axis=-1)) + np.sqrt(np.sum(gyro**2, axis=-1))


def spectral_residuals(
    params,
    measured: MeasuredSpectra,
    *,
    total_mass_kg: float,
    wheelbase_m: float,
    location_m: float,
    hump: Hump,
) -> np.ndarray:
    """The normalised residuals of a population, the vector whose norms make Eq. 9.

    ``r = [(Ŝacc − Sacc) / Nacc, (Ŝgyro − Sgyro) / Ngyro]`` with ``N = Σ S`` (l1) or
    ``sqrt(Σ S²)`` (l2); ``J = sqrt(Σ|r_acc|) + sqrt(Σ|r_gyro|)`` (l1) or
    ``|r_acc| + |r_gyro|`` (l2, Euclidean norms): :func:`misfit_from_residuals`.
    What a gradient-based polish works on
    (:func:`hcobs.calibration.search.refine_gauss_newton`).

    Returns
    -------
    ndarray of shape (n, 2 n_f)
    """
    sa, sg = model_spectra(
        params,
        measured,
        total_mass_kg=total_mass_kg,
        wheelbase_m=wheelbase_m,
        location_m=location_m,
        hump=hump,
    )
    return _residuals(sa, sg, measured)


def objective(
    params,
    measured: MeasuredSpectra,
    *,
    total_mass_kg: float,
    wheelbase_m: float,
    location_m: float,
    hump: Hump,
) -> np.ndarray:
    """Eq. 9 for a population: ``J = misfit(acc) + misfit(gyro)``.

    Each misfit is ``sqrt(Σ|Ŝ − S| / Σ S)`` over the band's bins (``norm="l1"``, the
    default) or ``sqrt(Σ(Ŝ − S)² / Σ S²)`` (``norm="l2"``), as the measurement's
    :class:`~hcobs.calibration.spectra.ObjectiveOptions` say.

    Parameters
    ----------
    params : ndarray of shape (n, 11)
        Physical unknowns (:data:`~hcobs.calibration.parameters.UNKNOWNS`); screening is
        not applied here.

    Returns
    -------
    ndarray of shape (n,)
        J (dimensionless; 0 for a perfect fit).

    Examples
    --------
    >>> from hcobs.simulation import simulate_hump_drive
    >>> from hcobs.vehicles import preset
    >>> car = preset("table3")
    >>> from hcobs.calibration.hump import Hump
    >>> from hcobs.calibration.spectra import measure_record
    >>> m = measure_record(simulate_hump_drive(car, seed=1).recording)
    >>> p = np.array([[car.kf, car.kr, car.cf, car.cr, car.ktf, car.ktr, car.Lf, car.mH,
    ...                car.mf, car.Iz, 10 / 3.6]])
    >>> J = objective(p, m, total_mass_kg=1098, wheelbase_m=2.87, location_m=1.8, hump=Hump())
    >>> bool(J[0] < 0.11)  # at the truth: the simulated hump's 1 cm sampling, ~0.2 % per channel
    True
    """
    r = spectral_residuals(
        params,
        measured,
        total_mass_kg=total_mass_kg,
        wheelbase_m=wheelbase_m,
        location_m=location_m,
        hump=hump,
    )
    return misfit_from_residuals(r, measured.options.norm)

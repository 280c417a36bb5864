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

import numpy as np

from hcobs.calibration.hump import Hump
from hcobs.calibration.response import frequency_response
from hcobs.calibration.spectra import MeasuredSpectra, smooth_bins

__all__ = ["model_spectra", "objective"]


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
    smoothed like the measurement.

    Parameters
    ----------
    params : ndarray of shape (n, 11)
    measured : MeasuredSpectra

    Returns
    -------
    acc, gyro : ndarray of shape (n, n_f)
    """
    fs = measured.sample_rate_hz
    f = measured.frequency_hz
    terms = measured.options.alias_terms
    shifts = np.arange(-terms, terms + 1) * fs
    grid = (f[None, :] - shifts[:, None]).ravel()
    acc, gyro = frequency_response(
        params,
        grid,
        total_mass_kg=total_mass_kg,
        wheelbase_m=wheelbase_m,
        location_m=location_m,
        hump=hump,
    )
    n = acc.shape[0]
    sa = (acc.real**2 + acc.imag**2).reshape(n, shifts.size, f.size).sum(axis=1)
    sg = (gyro.real**2 + gyro.imag**2).reshape(n, shifts.size, f.size).sum(axis=1)
    if measured.options.estimator == "smoothed":
        sa = smooth_bins(sa, measured.options.smoothing_bins)
        sg = smooth_bins(sg, measured.options.smoothing_bins)
    return sa, sg


def _misfit(model: np.ndarray, data: np.ndarray, norm: str) -> np.ndarray:
    """One channel's term of Eq. 9 per individual (rows of ``model``), dimensionless."""
    if norm == "l1":
        return np.sqrt(np.sum(np.abs(model - data), axis=-1) / np.sum(data))
    return np.sqrt(np.sum((model - data) ** 2, axis=-1) / np.sum(data**2))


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
    sa, sg = model_spectra(
        params,
        measured,
        total_mass_kg=total_mass_kg,
        wheelbase_m=wheelbase_m,
        location_m=location_m,
        hump=hump,
    )
    norm = measured.options.norm
    return _misfit(sa, measured.acc, norm) + _misfit(sg, measured.gyro, norm)

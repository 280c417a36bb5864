"""Is a filter's innovation sequence what its model says? NIS and a portmanteau test.

A filter whose model (``A``, ``C``, ``Q``, ``R``) is right produces innovations
``e[k] = y[k] - C x̂[k|k-1]`` that are zero-mean, white and of covariance ``S[k]``,
the filter's *prior* innovation covariance (``C P[k|k-1] Cᵀ + R``). Two tests of
that (``docs/method.md §14``):

:func:`nis_test`
    The normalised innovation squared, averaged over the record:
    ``NIS = (1/n) Σ_k e[k]ᵀ S[k]⁻¹ e[k]``. For Gaussian white innovations
    ``n · NIS ~ χ²(n p)``: the two-sided ``1 - alpha`` band is
    ``[χ²_(alpha/2)(n p), χ²_(1-alpha/2)(n p)] / n`` (Bar-Shalom, Li & Kirubarajan,
    *Estimation with Applications to Tracking and Navigation*, 2001, §5.4). It tests
    the *size* of the innovations (a too small or too large ``S``), not their colour.

    The band is for a *known* ``S``. When ``S`` comes from noise estimated on the same
    record (ALS), the mean NIS also carries the estimate's error: with
    ``statistic_std`` (the standard deviation of the mean NIS that the estimate's
    standard errors cause, e.g. by perturbing each parameter by its standard error)
    each half of the band widens to ``hypot(half, z · statistic_std)``,
    ``z = Φ⁻¹(1 - alpha/2)``, and the p-value is the normal one of
    ``(NIS - p) / sqrt(2 p / n + statistic_std²)``. On 30 000 samples the χ² band is
    ±1.2 % of ``p``, far tighter than a few-percent noise estimate: without the
    widening the test would judge the estimate's sampling error, not the model.
:func:`portmanteau_test`
    The multivariate portmanteau statistic of Hosking (J. Am. Stat. Assoc. 75 (1980)
    602–608), the multivariate form of Ljung & Box (1978)::

        Q_m = n² Σ_{j=1..m} tr(Ĉ_jᵀ Ĉ_0⁻¹ Ĉ_j Ĉ_0⁻¹) / (n - j),
        Ĉ_j = (1/n) Σ_{k=j..n-1} (e[k] - ē)(e[k-j] - ē)ᵀ

    asymptotically ``χ²(p² m)`` for a white sequence. It tests the *colour*
    (correlation over lags ``1..m``) whatever the covariance. For ``p = 1`` it is the
    Ljung–Box statistic times ``n / (n + 2)``.

    A right model's innovations of *high-passed* channels are not white: the
    predictor is linear and time-invariant, so it commutes with the preparation's
    high-pass, and its innovations are the white ones high-passed, every channel by
    the same filter. Their autocorrelation is that filter's, ``ρ_j I`` after the
    whitening by ``Ĉ_0`` (:func:`highpass_autocorrelation`: ``ρ_j ≈ −0.0042`` at
    lags 1–10 for 0.15 Hz at 100 Hz), and the plain statistic sees it: on 28 700
    samples of two channels its mean rises by ``n p Σ ρ_j² ≈ 10`` and a right model
    failed at ``alpha = 0.05`` in about 28 % of records (``docs/method.md §14``).
    ``null_autocorrelation=ρ`` tests against that null instead,
    ``Q_m = n² Σ_j |Ĉ_jʷ − ((n − j) / n) ρ_j I|_F² / (n − j)`` with ``Ĉ_jʷ`` the
    whitened ``Ĉ_j``: for ``ρ`` this small the sample autocorrelations' covariance is
    ``1 / n`` to within ``Σ ρ²`` (Bartlett's formula; Box, Jenkins & Reinsel, *Time
    Series Analysis*, §2.1.6), so the statistic keeps its ``χ²(p² m)`` law.

Time indexing: arrays are time first, row ``k`` of ``innovations`` is ``e[k]``;
units cancel (both statistics are dimensionless).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.stats

from hcobs._validation import InputError, as_finite_array, check_int, check_positive
from hcobs.constants import HIGHPASS_CUTOFF_HZ
from hcobs.estimation.als import _check_innovations, innovation_autocovariance

__all__ = [
    "NisResult",
    "PortmanteauResult",
    "highpass_autocorrelation",
    "nis_test",
    "portmanteau_test",
]

#: Default number of lags of :func:`portmanteau_test`.
DEFAULT_PORTMANTEAU_LAGS = 10


@dataclass(frozen=True)
class NisResult:
    """The normalised-innovation-squared test (module docstring).

    Attributes
    ----------
    statistic : float
        Mean NIS over the record (``p`` for a consistent filter).
    lower, upper : float
        The two-sided ``1 - alpha`` band of the mean NIS.
    dof : int
        ``n p``: degrees of freedom of ``n · NIS``.
    p_value : float
        Two-sided: ``2 min(F, 1 - F)`` with ``F`` the χ² distribution function at
        ``n · NIS``.
    passed : bool
        ``lower <= statistic <= upper``.
    alpha : float
    n_samples : int
    statistic_std : float
        The standard deviation of the mean NIS from an estimated ``S`` (0: ``S``
        known), already in ``lower``, ``upper`` and ``p_value``.
    chi2_band : tuple of float
        The band for a known ``S`` (equal to ``(lower, upper)`` when
        ``statistic_std`` is 0).
    """

    statistic: float
    lower: float
    upper: float
    dof: int
    p_value: float
    passed: bool
    alpha: float
    n_samples: int
    statistic_std: float = 0.0
    chi2_band: tuple[float, float] = (float("nan"), float("nan"))

    def to_dict(self) -> dict:
        """JSON-ready (plain floats, ints and bools)."""
        return {
            "statistic": self.statistic,
            "band": [self.lower, self.upper],
            "dof": self.dof,
            "p_value": self.p_value,
            "passed": self.passed,
            "alpha": self.alpha,
            "n_samples": self.n_samples,
            "statistic_std": self.statistic_std,
            "chi2_band": list(self.chi2_band),
        }


@dataclass(frozen=True)
class PortmanteauResult:
    """The multivariate portmanteau (Hosking / Ljung–Box) test (module docstring).

    Attributes
    ----------
    statistic : float
        ``Q_m``.
    dof : int
        ``p² m``.
    p_value : float
        ``P(χ²(dof) >= Q_m)``.
    passed : bool
        ``p_value >= alpha`` (no evidence of colour at that level).
    lags : int
        ``m``.
    alpha : float
    n_samples : int
    null_autocorrelation : tuple of float
        ``ρ_1 … ρ_m`` of the null (empty: white; module docstring).
    """

    statistic: float
    dof: int
    p_value: float
    passed: bool
    lags: int
    alpha: float
    n_samples: int
    null_autocorrelation: tuple[float, ...] = ()

    def to_dict(self) -> dict:
        """JSON-ready (plain floats, ints and bools)."""
        return {
            "statistic": self.statistic,
            "dof": self.dof,
            "p_value": self.p_value,
            "passed": self.passed,
            "lags": self.lags,
            "alpha": self.alpha,
            "n_samples": self.n_samples,
            "null_autocorrelation": list(self.null_autocorrelation),
        }


def _check_alpha(alpha) -> float:
    if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or not 0 < alpha < 1:
        raise InputError(f"alpha must be a number in (0, 1), got {alpha!r}")
    return float(alpha)


def _quadratic_forms(e: np.ndarray, S: np.ndarray) -> np.ndarray:
    """``e[k]ᵀ S[k]⁻¹ e[k]`` for a constant (p, p) or per-sample (n, p, p) ``S``."""
    try:
        factor = np.linalg.cholesky(S)
    except np.linalg.LinAlgError:
        raise InputError(
            "S must be symmetric positive definite, got a matrix that is not"
        ) from None
    if S.ndim == 2:
        # a (p, p) inverse and one product: a triangular solve with n right-hand sides
        # is far slower through LAPACK on a busy machine (17 ms for 2 x 500)
        whitened = e @ np.linalg.inv(factor).T
        return np.einsum("ki,ki->k", whitened, whitened)
    whitened = np.linalg.solve(factor, e[:, :, None])[:, :, 0]
    return np.einsum("ki,ki->k", whitened, whitened)


def nis_test(innovations, S, alpha: float = 0.05, *, statistic_std: float = 0.0) -> NisResult:
    """Normalised innovation squared of a record against the filter's prior covariance.

    Parameters
    ----------
    innovations : array_like of shape (n_samples, p)
        ``e[k]``, time first, finite (drop missing samples first).
    S : array_like of shape (p, p) or (n_samples, p, p)
        The *prior* innovation covariance ``C P[k|k-1] Cᵀ + R`` (constant, e.g. the
        steady-state filter's, or one per sample); symmetric positive definite.
    alpha : float
        Significance level of the two-sided band (default 0.05: the 95 % band).
    statistic_std : float, keyword-only
        Standard deviation of the mean NIS caused by an estimated ``S`` (module
        docstring); 0 (default) for a known ``S``, the χ² band.

    Returns
    -------
    NisResult

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> result = nis_test(rng.normal(size=(1000, 2)), np.eye(2))
    >>> result.passed, round(result.lower, 3), round(result.upper, 3)
    (True, 1.877, 2.126)
    """
    e = _check_innovations(innovations)
    n, p = e.shape
    alpha = _check_alpha(alpha)
    S = as_finite_array("S", S)
    if S.shape not in ((p, p), (n, p, p)):
        raise InputError(f"S must have shape ({p}, {p}) or ({n}, {p}, {p}), got {S.shape}")
    if not np.allclose(S, np.swapaxes(S, -1, -2), rtol=1e-10, atol=0):
        raise InputError("S must be symmetric, got an asymmetric matrix")
    spread = _check_statistic_std(statistic_std)
    total = float(_quadratic_forms(e, S).sum())
    dof = n * p
    chi2 = scipy.stats.chi2(dof)
    lower, upper = chi2.ppf(alpha / 2) / n, chi2.isf(alpha / 2) / n
    p_value = float(min(1.0, 2 * min(chi2.cdf(total), chi2.sf(total))))
    statistic = total / n
    chi2_band = (float(lower), float(upper))
    if spread > 0:
        z = float(scipy.stats.norm.isf(alpha / 2))
        lower = p - np.hypot(p - lower, z * spread)
        upper = p + np.hypot(upper - p, z * spread)
        scale = np.sqrt(2.0 * p / n + spread**2)
        p_value = float(2.0 * scipy.stats.norm.sf(abs(statistic - p) / scale))
    return NisResult(
        statistic=statistic,
        lower=float(lower),
        upper=float(upper),
        dof=dof,
        p_value=p_value,
        passed=bool(lower <= statistic <= upper),
        alpha=alpha,
        n_samples=n,
        statistic_std=spread,
        chi2_band=chi2_band,
    )


def _check_statistic_std(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
        raise InputError(f"statistic_std must be a non-negative number, got {value!r}")
    if not np.isfinite(value):
        raise InputError(f"statistic_std must be finite, got {value!r}")
    return float(value)


def highpass_autocorrelation(
    lags: int, *, sample_rate_hz: float, highpass_hz: float = HIGHPASS_CUTOFF_HZ
) -> np.ndarray:
    """``ρ_1 … ρ_lags``: the autocorrelation of white noise after the preparation's
    high-pass (:func:`hcobs.signals.preparation.highpass`, zero-phase Butterworth).

    The null of :func:`portmanteau_test` for the innovations of high-passed channels
    (module docstring). The filter's zero-phase impulse response ``k`` (the high-pass
    of a unit impulse far from the record's ends, where the even extension plays no
    part) gives ``ρ_j = Σ_i k_i k_(i+j) / Σ_i k_i²``; ``k`` decays as
    ``e^(−2π fc |t| / √2)`` (the Butterworth poles) and is kept over ``±20 / fc``
    seconds, where it has fallen below ``1e-30`` of its peak.

    Examples
    --------
    >>> rho = highpass_autocorrelation(3, sample_rate_hz=100.0, highpass_hz=0.15)
    >>> [round(float(r), 5) for r in rho]
    [-0.00418, -0.00418, -0.00418]
    """
    from hcobs.signals.preparation import highpass

    lags = check_int("lags", lags, minimum=1)
    fs = check_positive("sample_rate_hz", sample_rate_hz)
    fc = check_positive("highpass_hz", highpass_hz)
    half = int(np.ceil(20.0 * fs / fc)) + lags
    impulse = np.zeros(2 * half + 1)
    impulse[half] = 1.0
    k = highpass(impulse, sample_rate_hz=fs, cutoff_hz=fc)
    energy = float(k @ k)
    return np.array([float(k[:-j] @ k[j:]) / energy for j in range(1, lags + 1)])


def portmanteau_test(
    innovations,
    lags: int = DEFAULT_PORTMANTEAU_LAGS,
    alpha: float = 0.05,
    *,
    null_autocorrelation=None,
) -> PortmanteauResult:
    """Multivariate portmanteau (Hosking / Ljung–Box) test of whiteness.

    Parameters
    ----------
    innovations : array_like of shape (n_samples, p)
        ``e[k]``, time first, finite; the sample mean is removed.
    lags : int
        ``m``: correlations at lags ``1..m`` (1 .. n_samples // 4; default 10).
    alpha : float
        Significance level (default 0.05).
    null_autocorrelation : array_like of shape (lags,), keyword-only, optional
        ``ρ_1 … ρ_m``, the autocorrelation every channel has under the null, from a
        known filter common to all channels (e.g. :func:`highpass_autocorrelation` for
        the innovations of high-passed channels; module docstring); each ``|ρ_j| <
        0.1``. None (default): white.

    Returns
    -------
    PortmanteauResult

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> white = rng.normal(size=(2000, 2))
    >>> portmanteau_test(white).passed
    True
    >>> coloured = white + 0.8 * np.roll(white, 1, axis=0)
    >>> portmanteau_test(coloured).passed
    False
    """
    e = _check_innovations(innovations)
    n, p = e.shape
    alpha = _check_alpha(alpha)
    lags = check_int("lags", lags, minimum=1)
    if lags > n // 4 - 1:
        raise InputError(
            f"lags must be an integer in 1..{n // 4 - 1} (below a quarter of the {n} "
            f"innovation samples), got {lags}"
        )
    rho = np.zeros(lags)
    if null_autocorrelation is not None:
        rho = as_finite_array("null_autocorrelation", null_autocorrelation, shape=(lags,))
        if np.abs(rho).max() >= 0.1:
            # the χ² law rests on var(sample autocorrelation) ≈ 1 / n: a small ρ only
            raise InputError(
                "null_autocorrelation must be small (each |rho_j| < 0.1), got "
                f"{float(np.abs(rho).max()):.3g}"
            )
    centred = e - e.mean(axis=0)
    covariance = centred.T @ centred / n
    try:
        factor = np.linalg.cholesky(covariance)
    except np.linalg.LinAlgError:
        raise InputError(
            "innovations must have a non-singular covariance (no constant or duplicated "
            "channel), got a singular one"
        ) from None
    # whitened by Ĉ_0: the trace term is |Ĉ_j|_F² of the whitened sequence (invariance)
    whitened = centred @ np.linalg.inv(factor).T
    autocovariances = innovation_autocovariance(whitened, lags + 1)[1:]
    divisor = n - np.arange(1, lags + 1)
    # innovation_autocovariance divides lag j by n - j; Hosking's Ĉ_j divides by n
    biased = autocovariances * (divisor / n)[:, None, None]
    # the null's whitened lag-j autocovariance: ρ_j I (with Hosking's divisor n)
    biased = biased - (rho * divisor / n)[:, None, None] * np.eye(p)
    statistic = float(n**2 * np.sum(np.sum(biased**2, axis=(1, 2)) / divisor))
    dof = p * p * lags
    p_value = float(scipy.stats.chi2.sf(statistic, dof))
    return PortmanteauResult(
        statistic=statistic,
        dof=dof,
        p_value=p_value,
        passed=bool(p_value >= alpha),
        lags=lags,
        alpha=alpha,
        n_samples=n,
        null_autocorrelation=tuple(float(r) for r in rho)
        if null_autocorrelation is not None
        else (),
    )

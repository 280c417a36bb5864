"""Modal analysis of any vehicle model: undamped and damped modes, labelled from their shapes."""

from __future__ import annotations

import dataclasses

import numpy as np

from hcobs._validation import InputError
from hcobs.vehicles.base import VehicleModel

__all__ = ["ModalAnalysis", "Mode", "modal_analysis"]


@dataclasses.dataclass(frozen=True)
class Mode:
    """One vibration mode of a vehicle.

    Attributes
    ----------
    label : str
        One of the vehicle's :attr:`~hcobs.vehicles.VehicleModel.mode_labels` (for the
        half-car ``bounce``, ``pitch``, ``front axle hop`` or ``rear axle hop``): that of
        the coordinate carrying most of the mode's kinetic energy (see :func:`modal_analysis`).
    frequency_hz : float
        Undamped natural frequency, Hz (from ``K phi = w^2 M phi``).
    shape : ndarray of shape (n_q,)
        Undamped mode shape over the vehicle's coordinates, mass-normalised
        (``phi^T M phi = 1``), sign chosen so the largest-energy entry is positive.
    energy_fractions : ndarray of shape (n_q,)
        Share of the mode's kinetic energy in each coordinate, ``M_ii phi_i^2 / phi^T M phi``.
    damped_frequency_hz : float
        Damped natural frequency ``|Im(pole)| / 2 pi`` of the matching damped mode, Hz.
    damping_ratio : float
        Damping ratio of the matching damped mode (python-control ``damp``).
    pole : complex
        The damped pole with positive imaginary part (rad/s).
    """

    label: str
    frequency_hz: float
    shape: np.ndarray
    energy_fractions: np.ndarray
    damped_frequency_hz: float
    damping_ratio: float
    pole: complex


@dataclasses.dataclass(frozen=True)
class ModalAnalysis:
    """Modes of a vehicle, ascending by undamped natural frequency."""

    modes: tuple[Mode, ...]

    @property
    def natural_frequencies_hz(self) -> np.ndarray:
        """Undamped natural frequencies, Hz, ascending, shape (n_q,)."""
        return np.array([mode.frequency_hz for mode in self.modes])

    def by_label(self, label: str) -> Mode:
        """The mode with the given label."""
        for mode in self.modes:
            if mode.label == label:
                return mode
        labels = ", ".join(mode.label for mode in self.modes)
        raise InputError(f"mode label must be one of {labels}; got {label!r}")


def _energy_fractions(shapes: np.ndarray, mass_diag: np.ndarray) -> np.ndarray:
    """Rows: modes; columns: coordinates. shapes has modes as columns (n_q, m), maybe complex."""
    energy = np.abs(shapes) ** 2 * mass_diag[:, None]
    return (energy / energy.sum(axis=0, keepdims=True)).T


def _damped_poles(vehicle: VehicleModel, fractions: np.ndarray):
    """Per undamped mode, its damped pole and damping ratio, matched by eigenvector energy."""
    import control
    from scipy.optimize import linear_sum_assignment

    M, C, K, _ = vehicle.matrices()
    n = M.shape[0]
    mass_diag = np.diag(M)
    minv = np.diag(1.0 / mass_diag)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ K, -minv @ C]])
    _, zeta, poles = control.damp(
        control.ss(A, np.zeros((2 * n, 1)), np.eye(1, 2 * n), 0), doprint=False
    )
    eigenvalues, vectors = np.linalg.eig(A)
    upper = np.flatnonzero(eigenvalues.imag > 0)
    if upper.size != n:
        # An overdamped mode (two real poles): match all poles, keep the slowest per mode.
        upper = np.arange(eigenvalues.size)
    damped_fractions = _energy_fractions(vectors[:n, upper], mass_diag)
    # cost: undamped mode i vs damped pole j, by similarity of energy distribution.
    cost = np.abs(fractions[:, None, :] - damped_fractions[None, :, :]).sum(axis=2)
    und, dam = linear_sum_assignment(cost)
    damped_of = dict(zip(und, upper[dam], strict=True))
    matched = []
    for i in range(n):
        pole = complex(eigenvalues[damped_of[i]])
        ratio = float(zeta[int(np.argmin(np.abs(poles - pole)))])
        matched.append((pole if pole.imag >= 0 else pole.conjugate(), ratio))
    return matched


def modal_analysis(vehicle: VehicleModel) -> ModalAnalysis:
    """Undamped and damped modes of a vehicle, labelled from their shapes.

    Undamped modes solve ``K phi = w^2 M phi`` (``scipy.linalg.eigh``). Damped modes
    are the poles of the first-order form (Eq. 10–14) from python-control's ``damp``.
    Each mode is labelled by the coordinate that carries most of its kinetic energy
    (``M_ii |phi_i|^2``), with the vehicle's :attr:`~hcobs.vehicles.VehicleModel.mode_labels`
    assigned one-to-one by maximising the total energy share
    (``scipy.optimize.linear_sum_assignment``), and damped modes are matched to
    undamped ones the same way through the position part of their eigenvectors.
    Labels never come from the order of the frequencies: for the paper's Table 3
    vehicle the 8.43 Hz mode is the **rear** axle hop (``sqrt((kr + ktr)/mr) / 2 pi``),
    although the paper lists it as the front.

    Returns
    -------
    ModalAnalysis
        One :class:`Mode` per coordinate, ascending by undamped natural frequency.

    Examples
    --------
    >>> from hcobs.vehicles.files import preset
    >>> modes = modal_analysis(preset("table3"))
    >>> [round(float(f), 2) for f in modes.natural_frequencies_hz]
    [1.11, 1.46, 8.43, 10.02]
    >>> [m.label for m in modes.modes]
    ['bounce', 'pitch', 'rear axle hop', 'front axle hop']
    >>> [m.label for m in modal_analysis(preset("golden-car")).modes]
    ['bounce', 'axle hop']
    """
    import scipy.linalg
    from scipy.optimize import linear_sum_assignment

    M, _, K, _ = vehicle.matrices()
    omega2, shapes = scipy.linalg.eigh(K, M)  # ascending; columns M-orthonormal
    frequencies = np.sqrt(np.maximum(omega2, 0.0)) / (2 * np.pi)
    fractions = _energy_fractions(shapes, np.diag(M))
    rows, cols = linear_sum_assignment(-fractions)
    label_of = dict(zip(rows, cols, strict=True))
    modes = []
    for i, (pole, ratio) in enumerate(_damped_poles(vehicle, fractions)):
        shape = shapes[:, i].copy()
        if shape[int(np.argmax(fractions[i]))] < 0:
            shape = -shape
        modes.append(
            Mode(
                label=vehicle.mode_labels[label_of[i]],
                frequency_hz=float(frequencies[i]),
                shape=shape,
                energy_fractions=fractions[i],
                damped_frequency_hz=abs(pole.imag) / (2 * np.pi),
                damping_ratio=ratio,
                pole=pole,
            )
        )
    return ModalAnalysis(modes=tuple(modes))

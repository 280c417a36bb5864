"""Hump calibration (Eq. 8–9, Tables 4–6): a vectorised GA on a spectral objective.

A car drives over a known hump on a flat road; the phone records acc and gyro, and
the half-car parameters (normalised by the total mass the user gives) and the speed
are fitted to the spectra of those records. The package is split by concern, each
module importing only the ones listed before it:

- :mod:`~hcobs.calibration.parameters`: the unknowns of Eq. 8 and the Table 6 comparison;
- :mod:`~hcobs.calibration.hump`: the hump's geometry and Fourier transform;
- :mod:`~hcobs.calibration.response`: frequency responses of a population over the hump;
- :mod:`~hcobs.calibration.spectra`: record checks, measured spectra, objective options;
- :mod:`~hcobs.calibration.objective`: model spectra and the Eq. 9 misfit;
- :mod:`~hcobs.calibration.screening`: natural-frequency screening;
- :mod:`~hcobs.calibration.space`: the Table 4 search box;
- :mod:`~hcobs.calibration.search`: the GA (Table 5), DE and the Nelder–Mead refinement;
- :mod:`~hcobs.calibration.orchestration`: :func:`calibrate` and its result.
"""

from __future__ import annotations

from .hump import Hump
from .objective import model_spectra, objective
from .orchestration import CalibrationResult, calibrate
from .parameters import PAPER_TABLE6_ERRORS_PERCENT, UNKNOWNS, relative_errors_percent
from .response import frequency_response, frequency_response_matrix
from .screening import Screening, feasible, natural_frequencies
from .search import GAOptions, HumpProblem, RunResult, refine_nelder_mead, run_de, run_ga
from .space import DEFAULT_SPEED_RANGE_KMH, TABLE4_FACTORS, SearchSpace, search_space
from .spectra import (
    MIN_DURATION_S,
    MIN_PEAK_TO_NOISE,
    QUIET_TAIL_S,
    MeasuredSpectra,
    ObjectiveOptions,
    measure_record,
)

__all__ = [
    "DEFAULT_SPEED_RANGE_KMH",
    "MIN_DURATION_S",
    "MIN_PEAK_TO_NOISE",
    "PAPER_TABLE6_ERRORS_PERCENT",
    "QUIET_TAIL_S",
    "TABLE4_FACTORS",
    "UNKNOWNS",
    "CalibrationResult",
    "GAOptions",
    "Hump",
    "HumpProblem",
    "MeasuredSpectra",
    "ObjectiveOptions",
    "RunResult",
    "Screening",
    "SearchSpace",
    "calibrate",
    "feasible",
    "frequency_response",
    "frequency_response_matrix",
    "measure_record",
    "model_spectra",
    "natural_frequencies",
    "objective",
    "refine_nelder_mead",
    "relative_errors_percent",
    "run_de",
    "run_ga",
    "search_space",
]

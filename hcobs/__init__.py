"""hcobs: road profile and roughness (IRI) from a smartphone in an ordinary car.

A pitch half-car model as a :class:`control.StateSpace`, observability analysis,
Kalman filtering with Rauch–Tung–Striebel smoothing, hump calibration, ISO 8608
roads and the International Roughness Index. Method: Zhao, Nagayama & Xue,
J. Sound Vib. 457 (2019) 92–117.

The submodules are imported on demand (``hcobs.vehicles.halfcar``, ``hcobs.models.statespace``, ...)
so that ``import hcobs`` stays cheap.
"""

from hcobs._validation import InputError

__version__ = "0.1.0.dev0"
__all__ = ["InputError", "__version__", "als"]


def __getattr__(name: str):
    # PEP 562: ``hcobs.als`` (autocovariance least squares, docs/method.md §14) on first
    # use, so that ``import hcobs`` stays cheap.
    if name == "als":
        from hcobs.estimation.als import als

        return als
    raise AttributeError(f"module 'hcobs' has no attribute {name!r}")

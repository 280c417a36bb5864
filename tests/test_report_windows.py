"""The estimate report's window entries, with and without positions, against the entries
written out one window at a time (the formulation before: positions looked up for every
window, NaN read as None)."""

from __future__ import annotations

import math

import numpy as np

from hcobs.report.estimate import _window_entries


class _Positions:
    """What _window_entries reads of an estimate: positions linear in distance, unknown
    past 60 m (or none at all)."""

    def __init__(self, known: bool):
        self.has_positions = known

    def position_at(self, distance_m):
        x = np.asarray(distance_m, dtype=float)
        if not self.has_positions:
            return np.full(x.shape, np.nan), np.full(x.shape, np.nan)
        lat = np.where(x <= 60.0, 45.0 + 1e-5 * x, np.nan)
        return lat, np.where(x <= 60.0, 7.0 + 2e-5 * x, np.nan)


def _expected(estimate, table):
    def known(value):
        return None if math.isnan(value) else float(value)

    out = []
    for start, end, value in table.tolist():
        (lat0, lat1), (lon0, lon1) = estimate.position_at([start, end])
        out.append(
            {
                "start_m": start,
                "end_m": end,
                "iri_m_per_km": value,
                "start_latitude_deg": known(lat0),
                "start_longitude_deg": known(lon0),
                "end_latitude_deg": known(lat1),
                "end_longitude_deg": known(lon1),
            }
        )
    return out


def test_window_entries_with_and_without_positions():
    starts = np.arange(0.0, 80.0, 10.0)
    table = np.column_stack([starts, starts + 20.0, np.linspace(1.0, 3.0, starts.size)])
    for known in (True, False):
        estimate = _Positions(known)
        got = _window_entries(estimate, table)
        assert got == _expected(estimate, table)
        assert [list(entry) for entry in got] == [
            list(entry) for entry in _expected(estimate, table)
        ]
    assert _window_entries(_Positions(True), table)[0]["end_latitude_deg"] == 45.0 + 2e-4

"""Shared fixtures and reference vehicles for the test suite."""

from __future__ import annotations

import pytest

from hcobs.vehicles import HalfCar, preset


def scale_model_car() -> HalfCar:
    """A 1:10 radio-controlled car: masses ~kg, stiffnesses ~100 N/m (very different scale)."""
    return HalfCar(
        mH=1.6,
        mf=0.12,
        mr=0.14,
        cf=9.0,
        cr=11.0,
        kf=150.0,
        kr=190.0,
        ktf=2600.0,
        ktr=2900.0,
        Iz=0.021,
        Lf=0.13,
        L=0.29,
        name="scale_model",
    )


def truck() -> HalfCar:
    """A two-axle truck: masses ~10 t, stiffnesses ~1e6 N/m."""
    return HalfCar(
        mH=11000.0,
        mf=700.0,
        mr=1100.0,
        cf=18000.0,
        cr=30000.0,
        kf=4.0e5,
        kr=9.0e5,
        ktf=1.8e6,
        ktr=3.5e6,
        Iz=45000.0,
        Lf=2.1,
        L=4.8,
        name="truck",
    )


@pytest.fixture
def table3() -> HalfCar:
    return preset("table3")

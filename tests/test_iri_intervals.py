"""Posterior draws of the estimated profiles and the IRI intervals made from them.

The draws themselves are checked against the dense joint posterior in
``tests/test_posterior_samples.py``; here: that the pipeline places them on the grid
as it places the mean, combines the axles with the mean's weights, is reproducible
for a seed, and that the report's intervals are the draws' IRIs summarised as
documented (mean ± 1.96 sd), only when asked for.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from hcobs import InputError
from hcobs.pipeline.estimate import estimate_profile, stretches
from hcobs.pipeline.tyres import combine_tyres
from hcobs.report.estimate import IRI_INTERVAL_Z, estimate_report
from hcobs.roads import generate_iso8608
from hcobs.roads.roughness import iri
from hcobs.simulation.drive import simulate_drive
from hcobs.vehicles import preset
from tests._cli import run

DRAWS = 6


@pytest.fixture(scope="module")
def drive():
    car = preset("table3")
    road = generate_iso8608(length_m=500.0, road_class="C", seed=8).profile
    return car, simulate_drive(car, road, speed_mps=12.0, noise_percent=10, seed=8).recording


@pytest.fixture(scope="module")
def estimate(drive):
    car, recording = drive
    return estimate_profile(recording, car, posterior_samples=DRAWS, seed=11)


def test_draws_lie_where_the_mean_lies_and_repeat_for_a_seed(drive, estimate):
    car, recording = drive
    assert estimate.n_draws == DRAWS and estimate.posterior_seed == 11
    for name in estimate.profile_names:
        samples = estimate.samples(name)
        mean = estimate.track_m if name == "track" else estimate.tyre(name).profile_m
        assert samples.shape == (DRAWS, mean.size)
        assert np.array_equal(
            np.isfinite(samples), np.broadcast_to(np.isfinite(mean), samples.shape)
        )
    again = estimate_profile(recording, car, posterior_samples=DRAWS, seed=11)
    other = estimate_profile(recording, car, posterior_samples=DRAWS, seed=12)
    assert np.array_equal(again.samples("front"), estimate.samples("front"), equal_nan=True)
    assert not np.allclose(other.samples("front"), estimate.samples("front"), equal_nan=True)


def test_the_mean_estimate_is_unchanged_by_drawing(drive, estimate):
    car, recording = drive
    plain = estimate_profile(recording, car)
    assert np.array_equal(plain.track_m, estimate.track_m, equal_nan=True)
    assert plain.n_draws == 0
    with pytest.raises(InputError, match="no posterior draws"):
        plain.samples("track")


def test_the_track_draw_combines_the_axle_draws_with_the_mean_weights(estimate):
    front, rear = estimate.tyre("front"), estimate.tyre("rear")
    draw = estimate.draw(2)
    expected, _ = combine_tyres(draw["front"], front.std_m, draw["rear"], rear.std_m)
    assert np.array_equal(draw["track"], expected, equal_nan=True)
    with pytest.raises(InputError, match=r"index must be a posterior draw 0\.\.5"):
        estimate.draw(DRAWS)


def test_draws_scatter_about_the_mean_as_the_posterior_std_says(estimate):
    """In time (the sampled instants, no grid interpolation): the draws' spread is the
    smoother's standard deviation, to the Monte Carlo error of DRAWS draws."""
    draws = estimate.posterior_draws[0][:, :, 0]
    tyre = estimate.tyres[0]
    z = (draws - tyre.time_m) / tyre.time_std_m
    assert abs(np.mean(z**2) - 1.0) < 0.1  # ~60 000 values, correlated in time


def test_intervals_are_the_draws_iris_summarised(drive, estimate):
    _, recording = drive
    report = estimate_report(estimate, recording, recording_name="d", segment_m=100, step_m=50)
    entry = report["iri"]["track"]
    assert report["posterior_seed"] == 11 and entry["posterior_draws"] == DRAWS
    # the whole-profile interval, recomputed from the draws by iri() one at a time
    values = []
    for j in range(DRAWS):
        (piece,) = stretches(estimate.distance_m, estimate.draw(j)["track"])
        values.append(iri(piece).iri_m_per_km)
    centre, spread = np.mean(values), np.std(values, ddof=1)
    assert entry["iri_low_m_per_km"] == pytest.approx(centre - IRI_INTERVAL_Z * spread, rel=1e-9)
    assert entry["iri_high_m_per_km"] == pytest.approx(centre + IRI_INTERVAL_Z * spread, rel=1e-9)
    for window in entry["segments"]:
        assert 0 <= window["iri_low_m_per_km"] < window["iri_high_m_per_km"]


def test_no_interval_keys_without_draws(drive):
    car, recording = drive
    report = estimate_report(
        estimate_profile(recording, car), recording, recording_name="d", segment_m=100, step_m=50
    )
    assert "posterior_seed" not in report
    assert "iri_low_m_per_km" not in report["iri"]["track"]
    assert all("iri_low_m_per_km" not in w for w in report["iri"]["track"]["segments"])


def test_options_refuse_draws_without_the_smoother():
    from hcobs.pipeline.options import EstimateOptions

    with pytest.raises(InputError, match="need the smoother"):
        EstimateOptions(posterior_samples=3, smoother=False)
    with pytest.raises(InputError, match="posterior_samples"):
        EstimateOptions(posterior_samples=-1)


@pytest.fixture(scope="module")
def recording_csv(tmp_path_factory, drive):
    from hcobs.recordings.recording import write_recording

    path = tmp_path_factory.mktemp("intervals") / "drive.csv"
    write_recording(path, drive[1])
    return path


def test_cli_reports_intervals_in_json_and_text(capsys, recording_csv):
    args = ["estimate", recording_csv, "--segment-m", "100", "--step-m", "100", "--seed", "3"]
    status, out, err = run(capsys, *args, "--iri-intervals", "4", "--format", "json")
    assert status == 0, err
    report = json.loads(out)
    assert report["posterior_seed"] == 3
    assert all("iri_high_m_per_km" in w for w in report["iri"]["front"]["segments"])
    status, out, _ = run(capsys, *args, "--iri-intervals", "4", "--quiet")
    assert status == 0 and "95 % interval" in out and "from 4 posterior draws" in out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--iri-intervals", "1"], "--iri-intervals needs at least 2 draws, got 1"),
        (["--iri-intervals", "--no-smoother"], "--iri-intervals needs the smoother's posterior"),
    ],
)
def test_cli_refuses_bad_interval_requests(capsys, recording_csv, extra, message):
    status, _, err = run(capsys, "estimate", recording_csv, *extra)
    assert status == 2
    assert message in err and "Traceback" not in err

"""Monte Carlo draws: the same estimates in local processes, in one process and on a Dask cluster."""
import numpy as np
import pytest

from planner.config import Experiment
from planner.evaluate import evaluate
from planner.loop import baseline
from planner.parallel import fit_draws
from sid.flight.sensors import SensorModel
from sid.truth import make_truth
from tests.planner.conftest import write_experiment


@pytest.fixture(scope="module")
def draw_inputs(tmp_path_factory):
    experiment = Experiment.read(write_experiment(tmp_path_factory.mktemp("mc") / "exp.toml"))
    evaluation = evaluate(baseline(experiment), experiment)
    s = evaluation.maneuver.sample(experiment.rate_hz)
    clean = make_truth("table").fly({"t": s.t, "de": s.de, "da": s.da, "dr": s.dr}, evaluation.trim, sensors=SensorModel.noiseless())
    return evaluation.structure.spec, clean, dict(experiment.sensors.noise), evaluation.estimate.values


def test_processes_and_a_single_process_agree(draw_inputs):
    spec, clean, noise, start = draw_inputs
    local = fit_draws(spec, clean, noise, [1, 2, 3], start, workers=2)
    serial = fit_draws(spec, clean, noise, [1, 2, 3], start, workers=1)
    np.testing.assert_array_equal(local, serial)
    assert np.all(np.std(local, axis=0)[1:] > 0)  # different draws give different estimates


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_draws(draw_inputs):
    distributed = pytest.importorskip("distributed")
    spec, clean, noise, start = draw_inputs
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        remote = fit_draws(spec, clean, noise, [1, 2], start, scheduler=cluster.scheduler_address)
    np.testing.assert_array_equal(remote, fit_draws(spec, clean, noise, [1, 2], start, workers=1))

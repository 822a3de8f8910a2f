"""A sweep checks every swept value before a cluster starts, and its local cluster listens
on 127.0.0.1 only, with no dashboard unless asked for."""
from __future__ import annotations

import contextlib

import pytest

from cosim.sweep import runner
from tests.hostile import refused


@pytest.fixture
def no_cluster(monkeypatch):
    """Fail the test if a cluster is asked for."""
    def refuse(*args, **kwargs):
        raise AssertionError("a cluster was started")
    monkeypatch.setattr(runner, "dask_client", refuse)


@pytest.mark.parametrize("option, value, problem", [
    ("--grid", "vsc.phi=0.1,abc", r"--grid vsc\.phi='abc': .*figure2\.yaml:\d+: block 'vsc': "
                                  r"parameter 'phi' must be a number, got 'abc'"),
    ("--grid", "plant.m2=1.0,-1", r"--grid plant\.m2=-1: .*parameter 'm2' must be > 0"),
])
def test_a_swept_value_that_fails_validation_is_exit_2_before_the_cluster(
        tmp_path, cli, figure2_yaml, no_cluster, option, value, problem):
    out = tmp_path / "sweep"
    refused(cli("sweep", figure2_yaml, option, value, "--out", out), problem)
    assert not out.exists()


def test_uniform_ends_are_checked(tmp_path, cli, figure2_yaml, no_cluster):
    refused(cli("sweep", figure2_yaml, "--sample", "3", "--uniform", "plant.m2=-1,2",
                "--out", tmp_path / "s"), r"--uniform plant\.m2=-1\.0: .*must be > 0")


def test_a_normal_draw_outside_the_range_is_refused_before_the_cluster(tmp_path, cli,
                                                                       figure2_yaml,
                                                                       no_cluster):
    """plant.m2 ~ N(0.5, 0.3): its mean is valid, but 200 draws go below 0 (m2 > 0)."""
    refused(cli("sweep", figure2_yaml, "--sample", "200", "--normal", "plant.m2=0.5,0.3",
                "--out", tmp_path / "s"), r"--normal plant\.m2=-[0-9.e-]+: .*must be > 0")


def test_normal_draws_inside_the_range_pass_the_check(figure2_yaml):
    from cosim.sweep.cases import SweepPlan
    plan = SweepPlan(normal=[("plant.m2", 1.0, 0.01)], samples=50)
    runner._check_arguments(str(figure2_yaml), plan, {})        # no error
    lowest = min(d["plant.m2"] for d in plan.draws())
    assert ("--normal", "plant.m2", lowest) in runner._values_to_check(plan)


class FakeCluster:
    def __init__(self, **options):
        FakeCluster.options = options

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


@contextlib.contextmanager
def fake_client(cluster):
    yield type("C", (), {"dashboard_link": "http://127.0.0.1:1/status"})()


@pytest.mark.parametrize("dashboard", [False, True])
def test_the_local_cluster_listens_on_localhost_only(monkeypatch, dashboard):
    import distributed
    monkeypatch.setattr(distributed, "LocalCluster", FakeCluster)
    monkeypatch.setattr(distributed, "Client", fake_client)
    with runner.dask_client(workers=1, dashboard=dashboard):
        pass
    assert FakeCluster.options["host"] == "127.0.0.1"
    assert FakeCluster.options["dashboard_address"] == "127.0.0.1:0"
    assert FakeCluster.options["scheduler_kwargs"] == {"dashboard": dashboard}


@pytest.mark.slow
@pytest.mark.parametrize("dashboard", [False, True])
def test_a_real_local_cluster_is_on_localhost_with_a_dashboard_only_if_asked(dashboard):
    import urllib.error
    import urllib.request

    with runner.dask_client(workers=1, dashboard=dashboard) as client:
        info = client.scheduler_info()
        assert client.scheduler.address.startswith("tcp://127.0.0.1:")
        assert all(w.startswith("tcp://127.0.0.1:") for w in info["workers"])
        port = info["services"]["dashboard"]
        assert port != 8787
        try:
            status = urllib.request.urlopen(f"http://127.0.0.1:{port}/status", timeout=30).status
        except urllib.error.HTTPError as error:
            status = error.code
        assert status == (200 if dashboard else 404)

"""benchmarks/peers.py: the CasADi transcription of Problem 2 is the project's problem.

Checks that the CasADi objective, dynamics defects and defect Jacobian equal the project's
at random points (nominal and ML), that CasADi's Ipopt and the project's Ipopt at a tight
tolerance return the same plan, that fatrop's structure detection accepts the stage-wise
layout, and that the package itself never imports casadi. Measured (CasADi 3.8.2, pydrake
of constraints.txt): values agree to ~1e-16, plans to ~1e-8.
"""

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("casadi")

ROOT = Path(__file__).resolve().parents[1]


def _load_peers():
    spec = importlib.util.spec_from_file_location("peers_benchmark",
                                                  ROOT / "benchmarks" / "peers.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while being built
    spec.loader.exec_module(module)
    return module


peers = _load_peers()


@pytest.fixture(scope="module", params=["nominal", "ml"])
def setup(request):
    """(name, MpcProblem, CasadiOcp) for each problem."""
    problem, basis, a_hat, surface = peers.build_problem(request.param)
    return request.param, problem, peers.casadi_problem(problem.description, basis, a_hat,
                                                        surface)


def test_transcription_equals_the_project_at_random_points(setup):
    name, problem, ocp = setup
    d = problem.description
    for z, reference in peers.random_points(d, count=10, seed=1):
        f_ref = peers.description_objective(d, z, reference)
        assert ocp.objective(z, reference) == pytest.approx(f_ref, rel=1e-9)
        g_ref, J_ref = problem.defects_and_jacobian(z)
        g, J = ocp.defects_and_jacobian(z)
        scale = max(1.0, float(np.max(np.abs(g_ref))))
        np.testing.assert_allclose(g, g_ref, rtol=0, atol=1e-9 * scale)  # seen 4e-16
        np.testing.assert_allclose(J, J_ref, rtol=0, atol=1e-9 * np.max(np.abs(J_ref)))


def test_variable_order_round_trips(setup):
    _, problem, ocp = setup
    z = np.arange(problem.description.size, dtype=float)
    assert np.array_equal(ocp.to_z(ocp.to_w(z)), z)
    # Stage-wise: x_0, u_0, x_1, ...
    d = problem.description
    w = ocp.to_w(z)
    assert np.array_equal(w[:9], z[d.state_columns[0]])
    assert np.array_equal(w[9:13], z[d.input_columns[0]])
    assert np.array_equal(w[13:22], z[d.state_columns[1]])


def _instance(problem):
    """The second solve of the figure-8 (warm-started from the first plan, shifted)."""
    return peers.record_instances(problem, duration=0.4)[1]


def test_casadi_ipopt_and_project_ipopt_give_the_same_plan():
    problem, _, _, _ = peers.build_problem("nominal")
    ocp = peers.casadi_problem(problem.description)
    instance = _instance(problem)
    (pair,) = peers.tight_solve_pair("nominal", peers.QuadrotorParams(), ocp, [instance])
    assert pair["project_ok"] and pair["casadi_ok"]
    assert pair["states"] < 1e-5 and pair["inputs"] < 1e-5  # seen 5e-10, 8e-9
    assert pair["cost_rel"] < 1e-9
    # The CasADi objective at the project's plan is the cost Drake evaluated for it.
    assert pair["reported_cost_rel"] < 1e-9  # seen 1e-13


def test_fatrop_detects_the_stage_structure():
    problem, _, _, _ = peers.build_problem("nominal")
    mpc = problem.description.mpc
    ocp = peers.casadi_problem(problem.description)
    plugin, options = peers.casadi_solver_specs(mpc, ocp)["CasADi fatrop, exact Hessian"]
    options = dict(options, fatrop=dict(options["fatrop"], tol=1e-9, max_iter=200))
    solver = peers.CasadiSolver(ocp, plugin, options, "fatrop_test")
    instance = _instance(problem)
    arguments = solver.arguments(instance.x0, instance.reference, instance.guess_states,
                                 instance.guess_inputs)
    z, _, stats = solver.solve_timed(arguments)
    assert stats["success"]
    assert stats["N"] == mpc.horizon
    assert list(stats["nx"]) == [9] * (mpc.horizon + 1)
    assert list(stats["nu"]) == [4] * mpc.horizon + [0]
    assert np.max(np.abs(problem.defects(z))) < 1e-9
    reference = peers.tight_casadi_ipopt(ocp)
    z_ref, _, _ = reference.solve_timed(arguments)
    assert np.max(np.abs(z - z_ref)) < 1e-5  # seen 1e-11


def test_main_without_casadi_names_the_install(monkeypatch, capsys):
    monkeypatch.setattr(peers, "ca", None)
    with pytest.raises(SystemExit) as exit_info:
        peers.main(["--skip-check"])
    assert exit_info.value.code == 2
    assert "pip install -e '.[bench]'" in capsys.readouterr().err


def test_package_does_not_import_casadi():
    code = ("import drake_mlmpc, drake_mlmpc.planner.problem, drake_mlmpc.planner.sqp, drake_mlmpc.flight.runner, "
            "sys; assert 'casadi' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


class _Recorder:
    """A stand-in back end that records which instance it was asked to solve, in order."""

    def __init__(self, name, log):
        self.name, self.log = name, log

    def solve(self, x0, reference, guess_states, guess_inputs):
        self.log.append((self.name, float(x0[0])))


def test_interleaved_times_take_turns_on_every_instance():
    """Every solver solves every instance once a round (plus one warm-up), the solvers in
    turns on each instance, and who goes first rotates, so no solver always follows
    another."""
    instances = [peers.Instance(0.0, np.full(9, float(n)), np.zeros((21, 9)),
                                np.zeros((21, 9)), None) for n in range(4)]
    log = []
    solvers = {name: _Recorder(name, log) for name in ("a", "b", "c")}
    times = peers.interleaved_times(solvers, instances, rounds=2)
    assert set(times) == {"a", "b", "c"}
    assert all(t.shape == (4,) and np.all(np.isfinite(t)) and np.all(t >= 0)
               for t in times.values())
    timed = log[3:]  # after one warm-up solve each
    assert len(timed) == 3 * 4 * 2
    for k in range(0, len(timed), 3):  # each instance is solved by all three in a row
        turn = timed[k:k + 3]
        assert sorted(name for name, _ in turn) == ["a", "b", "c"]
        assert len({n for _, n in turn}) == 1
    assert {timed[k][0] for k in range(0, len(timed), 3)} == {"a", "b", "c"}


def test_paired_ratio_is_the_median_of_the_per_instance_ratios():
    b = np.array([1.0, 2.0, 4.0, 8.0, 16.0])
    ratio, low, high = peers.paired_ratio(3.0 * b, b)
    assert ratio == pytest.approx(3.0) and low == pytest.approx(3.0) and high == pytest.approx(3.0)
    ratio, low, high = peers.paired_ratio(np.array([1.0, 2.0, 3.0, 4.0, 50.0]), np.ones(5))
    assert ratio == 3.0 and 1.0 <= low <= 3.0 <= high <= 50.0

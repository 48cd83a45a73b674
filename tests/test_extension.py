"""Extending the library without copying it: a disturbance of one's own, a true vehicle that
differs from the believed one, a configuration of one's own, a model and metric of one's
own; and the layering that keeps the learned model free of systems and diagrams."""

import dataclasses
import subprocess
import sys

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem

from drake_mlmpc.flight import configurations
from drake_mlmpc.flight.configurations import Configuration
from drake_mlmpc.model.trajectories import Figure8
from drake_mlmpc.report.comparison import run_experiment
from drake_mlmpc.flight.runner import build, fly
from drake_mlmpc.scenario.scenario import Scenario

FORCE = np.array([0.0, 1.5, 0.0])
HOVER = Scenario(name="hover", duration=4.0,
                 reference=Figure8(centre=(0.0, 0.0, 1.0), amplitude_x=0.0, amplitude_z=0.0))


class ConstantForce(LeafSystem):
    """A user's disturbance source: a constant inertial force. Ports: state -> disturbance_force."""

    def __init__(self, force):
        super().__init__()
        self._force = np.array(force, dtype=float)
        self.DeclareVectorInputPort("state", 12)
        self.DeclareVectorOutputPort("disturbance_force", 3, self._calc)

    def _calc(self, context, output):
        output.SetFromVector(self._force)


def steady_error(run, after=3.0):
    keep = run.result.times >= after
    return (run.result.states[keep, 0:3] - run.result.references[keep, 0:3]).mean(axis=0)


def steady_error_estimate(run, after=3.0):
    return run.result.estimate[run.result.times >= after].mean(axis=0)


@pytest.fixture(scope="module")
def constant_force_runs(basis, metric):
    return {c: fly(c, HOVER, basis, metric, disturbance=lambda s: ConstantForce(FORCE))
            for c in ("nominal", "ml-mpc")}


@pytest.mark.slow
def test_a_constant_force_flies_through_the_disturbance_hook(constant_force_runs):
    for config, run in constant_force_runs.items():
        # The diagram's "disturbance" is the user's system, and the force logger logs it.
        np.testing.assert_array_equal(run.result.true_force, np.tile(FORCE, (len(run.result.times), 1)))
        # The estimator sees the force through the residual of the state it measures.
        np.testing.assert_allclose(steady_error_estimate(run), FORCE, atol=0.05)
    # Position PD alone: at least its static deflection F / (m k_p) = 9.4 cm downwind
    # (re-planning from the displaced state adds to it: 12.1 cm measured).
    e = steady_error(constant_force_runs["nominal"])
    assert 1.5 / 16.0 <= e[1] < 0.2
    # The full method puts the estimated force in its prediction: 0.1 mm measured.
    assert np.linalg.norm(steady_error(constant_force_runs["ml-mpc"])) < 0.005


def test_the_hooked_system_is_named_disturbance_and_checked(basis, metric):
    built = build("ml-cbac", HOVER, basis=basis, metric=metric,
                  disturbance=lambda s: ConstantForce(FORCE))
    assert isinstance(built.system("disturbance"), ConstantForce)

    class NoState(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareVectorOutputPort("disturbance_force", 3, lambda c, o: None)

    class WrongSize(ConstantForce):
        def __init__(self):
            LeafSystem.__init__(self)
            self.DeclareVectorInputPort("state", 12)
            self.DeclareVectorOutputPort("disturbance_force", 2, lambda c, o: None)

    with pytest.raises(ValueError, match="NoState has no input port 'state'"):
        build("nominal", HOVER, disturbance=lambda s: NoState())
    with pytest.raises(ValueError, match="'disturbance_force' has size 2, expected 3"):
        build("nominal", HOVER, disturbance=lambda s: WrongSize())
    with pytest.raises(TypeError, match="callable scenario -> LeafSystem"):
        build("nominal", HOVER, disturbance=ConstantForce(FORCE))
    with pytest.raises(TypeError, match="must be a Drake System"):
        build("nominal", HOVER, disturbance=lambda s: "wind")


@pytest.mark.slow
def test_a_heavier_true_vehicle_is_simulated_while_the_controllers_believe_the_nominal(basis,
                                                                                       metric):
    believed = HOVER.quadrotor
    heavy = dataclasses.replace(HOVER, true_quadrotor=dataclasses.replace(believed, mass=1.3))
    built = build("ml-mpc", heavy, basis=basis, metric=metric)
    assert built.system("plant").params.mass == 1.3
    assert built.system("planner").problem.description.params.mass == believed.mass
    runs = {c: fly(c, heavy, basis, metric) for c in ("nominal", "ml-mpc")}
    # The nominal loop sags under the unexpected 0.3 kg (2.9 N): 15.8 cm measured.
    assert steady_error(runs["nominal"])[2] < -0.1
    # The estimator takes the missing thrust as a force: y = -(0.3 / 1.3) f_u = -2.94 N.
    np.testing.assert_allclose(steady_error_estimate(runs["ml-mpc"]), [0, 0, -2.94], atol=0.1)
    assert np.linalg.norm(steady_error(runs["ml-mpc"])) < 0.005
    # Without a true vehicle the two are one.
    assert HOVER.simulated_quadrotor is HOVER.quadrotor


def test_true_vehicle_with_another_gravity_is_rejected():
    with pytest.raises(ValueError, match="true_quadrotor gravity"):
        dataclasses.replace(HOVER, true_quadrotor=dataclasses.replace(HOVER.quadrotor,
                                                                      gravity=9.7))


@pytest.fixture
def scratch_registries():
    """The registries of configurations, back ends and truths as they were, after the test."""
    from drake_mlmpc.planner import backends
    from drake_mlmpc.scenario import truths
    with configurations.REGISTRY.temporarily(), backends.REGISTRY.temporarily(), \
            truths.REGISTRY.temporarily():
        yield


def test_a_registered_configuration_is_flown_by_the_runner(scratch_registries):
    seen = []

    def pd_only(scenario, meshcat=None, basis=None, metric=None, disturbance=None):
        seen.append(scenario.name)
        return configurations.get("nominal").build(scenario, meshcat, None, None, disturbance)

    configurations.register(Configuration("pd-only", "the nominal stack, no estimator", pd_only))
    assert "pd-only" in configurations.names()
    runs = run_experiment("figure8", ("pd-only",), duration=0.4, progress=False)
    # The builder gets the scenario as it is (the replay's label and colour travel in a Viewer).
    assert [r.configuration for r in runs] == ["pd-only"] and seen == ["figure8_wind12"]
    with pytest.raises(ValueError, match="already registered"):
        configurations.register(Configuration("pd-only", "again", pd_only))
    with pytest.raises(ValueError, match="lower-case and hyphenated"):
        Configuration("ML_MPC", "underscored", pd_only)
    with pytest.raises(ValueError, match="unknown configuration 'ml_mpc'.*'ml-mpc'"):
        configurations.get("ml_mpc")


def test_the_learned_model_package_imports_no_system_or_diagram():
    code = ("import sys, drake_mlmpc.learning; print(' '.join(m for m in sys.modules if "
            "m.startswith(('drake_mlmpc.systems', 'drake_mlmpc.diagrams', 'drake_mlmpc.flight.datagen', "
            "'pydrake.systems'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", out.stdout


def test_a_back_end_is_one_registry_entry(scratch_registries):
    """A back end registered once is what MpcParams, the planner, experiments, campaign specs
    and the command line take."""
    from drake_mlmpc.planner import backends
    from drake_mlmpc.campaign import expand_campaign
    from drake_mlmpc.cli import main
    from drake_mlmpc.planner.backends import with_backend
    from drake_mlmpc.planner.sqp import SqpSolver
    made = []

    def two_qps(problem, mpc):
        made.append(mpc.backend)
        return SqpSolver(problem, 2)

    backends.register(backends.Backend("sqp2", "SQP, two QPs a solve", two_qps,
                                       replan_period=0.1))
    scenario = with_backend(HOVER, "sqp2", duration=0.4)
    assert scenario.mpc.backend == "sqp2" and scenario.mpc.period == 0.1
    run = fly("nominal", scenario)
    assert made == ["sqp2"] and run.metrics["solves"] == 4 and run.metrics["fallbacks"] == 0
    runs = expand_campaign({"backend": "sqp2", "configurations": ["nominal"],
                            "scenarios": [{"preset": "figure8", "duration": 0.2}]})
    assert runs[0].backend == "sqp2"
    # The command line takes the new name (its check reads the registry when run runs).
    assert main(["run", "figure8", "--backend", "sqp2", "--config", "list"]) == 0
    with pytest.raises(SystemExit) as refused:
        main(["run", "figure8", "--backend", "sqp3", "--config", "list"])
    assert refused.value.code == 2
    with pytest.raises(ValueError, match="unknown planner back end 'sqp3'; choose from"):
        fly("nominal", dataclasses.replace(HOVER, mpc=dataclasses.replace(HOVER.mpc,
                                                                          backend="sqp3")))
    with pytest.raises(ValueError, match="already registered"):
        backends.register(backends.Backend("sqp2", "again", two_qps))


def test_a_truth_is_one_registry_entry_or_an_import_path(scratch_registries, monkeypatch,
                                                         tmp_path):
    """A truth registered once, or a factory named by import path, is flown from a scenario,
    a scenario file and a campaign, and checked where they are read."""
    from drake_mlmpc.scenario import truths
    from drake_mlmpc.campaign import CampaignSpecError, LocalExecutor, run_campaign
    from drake_mlmpc.scenario.files import ScenarioFileError, scenario_from_dict
    truths.register(truths.Truth("push", "a constant 1.5 N push along +y",
                                 lambda scenario: ConstantForce(FORCE)))
    short = dataclasses.replace(HOVER, duration=0.5,
                                truth=dataclasses.replace(HOVER.truth, kind="push"))
    run = fly("nominal", short)
    np.testing.assert_allclose(run.result.true_force, np.tile(FORCE, (len(run.result.times), 1)))
    assert scenario_from_dict({"preset": "figure8", "truth": {"kind": "push"}}).truth.kind \
        == "push"
    # By import path: a module of one's own, found from the current folder.
    (tmp_path / "my_forces.py").write_text(
        "import numpy as np\n"
        "from test_extension import ConstantForce\n"
        "def down(scenario):\n"
        "    return ConstantForce(np.array([0.0, 0.0, -2.0]))\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", list(sys.path))  # the current folder is appended to it
    spec = {"name": "t", "configurations": ["nominal"], "backend": "rti", "seeds": 1,
            "scenarios": [{"preset": "figure8", "name": "figure8", "duration": 0.3}],
            "truths": [{"name": "down", "truth": {"kind": "my_forces:down"}}]}
    row, = run_campaign(spec, str(tmp_path / "t.csv"), LocalExecutor(1), progress=False)
    assert row["crashed"] == 0 and row["truth"] == "down"
    with pytest.raises(ScenarioFileError, match=r"scenario.truth.kind: truth kind "
                                                r"'my_forces:up': 'my_forces' has no 'up'"):
        scenario_from_dict({"preset": "figure8", "truth": {"kind": "my_forces:up"}})
    with pytest.raises(CampaignSpecError, match=r"campaign.truths\[0\] \('down'\).*no_module"):
        run_campaign(dict(spec, truths=[{"name": "down", "truth": {"kind": "no_module:f"}}]),
                     str(tmp_path / "u.csv"), LocalExecutor(1), progress=False)


CONTROLLER_MODULE = '''
"""A configuration of a user's own, in a file of its own."""
from drake_mlmpc.diagrams import build_nominal_mpc


def build(scenario, *, meshcat=None, basis=None, metric=None, disturbance=None):
    """the nominal stack, built from a user's file"""
    return build_nominal_mpc(scenario, meshcat=meshcat, estimator_basis=basis,
                             disturbance=disturbance)
'''


def test_a_configuration_is_named_by_its_import_path_on_the_command_line_and_in_a_campaign(
        tmp_path, monkeypatch, capsys):
    """Like a truth, a configuration of one's own flies by import path, unregistered: from
    ``fly``, ``drake-mlmpc run --config module:function`` and a campaign's configurations."""
    import json

    from drake_mlmpc.campaign import CampaignSpecError, LocalExecutor, expand_campaign, run_campaign
    from drake_mlmpc.cli import main
    (tmp_path / "user_controller_x.py").write_text(CONTROLLER_MODULE)
    monkeypatch.chdir(tmp_path)
    path = "user_controller_x:build"
    found = configurations.get(path)
    assert found.name == path and found.description == "the nominal stack, built from a user's file"
    assert path not in configurations.names()  # named, not registered
    out = tmp_path / "run.json"
    assert main(["run", "figure8", "--backend", "rti", "--config", "nominal", path,
                 "--duration", "0.3", "--quiet", "--json", str(out)]) == 0
    runs = {r["configuration"]: r for r in json.loads(out.read_text())["runs"]}
    assert set(runs) == {"nominal", path}
    assert runs[path]["rmse"] == runs["nominal"]["rmse"]  # the same stack, the same flight
    spec = {"name": "own", "backend": "rti", "seeds": 1, "configurations": [path],
            "scenarios": [{"preset": "figure8", "duration": 0.3}]}
    rows = run_campaign(spec, str(tmp_path / "own.csv"), LocalExecutor(1), progress=False)
    assert [r["configuration"] for r in rows] == [path] and rows[0]["crashed"] == 0
    with pytest.raises(CampaignSpecError, match="no_such_module_y"):
        expand_campaign(dict(spec, configurations=["no_such_module_y:build"]))
    with pytest.raises(ValueError, match="import path"):
        configurations.register(Configuration("user:build", "a registered path", found.builder))


def test_a_configurations_own_parameters_change_from_fly_and_from_a_campaign(tmp_path):
    """nominal-pid's integral gain is its parameter: zero flies exactly the nominal stack,
    the default does not; a campaign variant's params fly it, and a wrong name is refused."""
    from drake_mlmpc.campaign import CampaignSpecError, LocalExecutor, expand_campaign, run_campaign
    from drake_mlmpc.flight.configurations import PidParams
    from drake_mlmpc.scenario.scenario import figure8
    assert configurations.get("nominal-pid").params == PidParams()
    sc = dataclasses.replace(figure8(12.0, duration=1.0), mpc=dataclasses.replace(
        figure8().mpc, backend="rti", period=0.02))
    nominal = fly("nominal", sc).metrics["rmse"]
    zero = fly("nominal-pid", sc, params={"k_integral": [0.0, 0.0, 0.0]}).metrics["rmse"]
    default = fly("nominal-pid", sc).metrics["rmse"]
    assert zero == nominal and default != nominal
    with pytest.raises(ValueError, match="unknown parameter.*k_p"):
        fly("nominal-pid", sc, params={"k_p": 3.0})
    with pytest.raises(ValueError, match="'nominal' has no parameters"):
        fly("nominal", sc, params={"k_integral": [1, 1, 1]})
    spec = {"name": "gains", "backend": "rti", "seeds": 1, "scenarios": [
        {"preset": "figure8", "duration": 1.0}], "configurations": [
        "nominal", {"name": "pid-zero", "configuration": "nominal-pid",
                    "params": {"k_integral": [0, 0, 0]}}]}
    rows = {r["configuration"]: r for r in run_campaign(spec, str(tmp_path / "g.csv"),
                                                        LocalExecutor(1), progress=False)}
    assert rows["pid-zero"]["rmse"] == rows["nominal"]["rmse"]
    bad = dict(spec, configurations=[{"name": "pid-x", "configuration": "nominal-pid",
                                      "params": {"k_i": [1, 1, 1]}}])
    with pytest.raises(CampaignSpecError, match=r"configurations\[0\]\.params.*k_i"):
        expand_campaign(bad)

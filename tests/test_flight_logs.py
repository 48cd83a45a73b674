"""Flight logs as D_meta: frames both ways, PX4 ULogs written by the simulator and read back
(residual against the known force), every bad input refused in one line with exit 1 and
nothing written, the CSV reader sharing the rest, and the data set trained on.

Every log here is written by the tests themselves (the simulator's flights through
:func:`drake_mlmpc.flight.datagen.write_flight_logs` or the ULog writer)."""

import math
import os
from dataclasses import replace

import numpy as np
import pytest

from drake_mlmpc.cli import main
from drake_mlmpc.flight.datagen import flights, write_flight_logs
from drake_mlmpc.model.dynamics import rotation
from drake_mlmpc.flightlogs import dataset_from_logs
from drake_mlmpc.flightlogs.csvlog import read_csv, write_csv
from drake_mlmpc.flightlogs.frames import (ned_from_world, normalized_from_thrust,
                                           quaternion_to_rotation, rotation_to_quaternion,
                                           thrust_from_normalized, world_from_ned)
from drake_mlmpc.flightlogs.px4 import (GROUND_TIME, read_ulog, simulated_topics,
                                        write_simulated_ulog)
from drake_mlmpc.flightlogs.records import (FlightLogError, FlightRecord, LogOptions, Signal,
                                            airborne_intervals, resample, to_dataset)
from drake_mlmpc.flightlogs.report import residual_rmse
from drake_mlmpc.flightlogs.ulog_format import Topic, write_ulog
from drake_mlmpc.learning.dataset import DatasetConfig, MetaDataset
from drake_mlmpc.model.params import QuadrotorParams

pytest.importorskip("pyulog")

SMALL = DatasetConfig(train_speeds=(0.0, 8.0), test_speeds=(4.0,), ground_duration=4.0,
                      platform_duration=3.0)
PARAMS = QuadrotorParams()


def random_states(n, seed=0):
    rng = np.random.default_rng(seed)
    eta = np.column_stack([rng.uniform(-1.2, 1.2, n), rng.uniform(-1.2, 1.2, n),
                           rng.uniform(-math.pi, math.pi, n)])
    return rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), eta, rng.normal(size=(n, 3))


# -- frames ---------------------------------------------------------------------------------

def test_frames_convert_both_ways():
    p, v, eta, w = random_states(500)
    back = world_from_ned(*ned_from_world(p, v, eta, w))
    for a, b in zip((p, v, eta, w), back):
        np.testing.assert_allclose(b, a, atol=1e-12)
    # and from PX4's side: random quaternions (either sign) come back as the same rotation
    rng = np.random.default_rng(1)
    q = rng.normal(size=(500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    pos = rng.normal(size=(500, 3))
    p2, _, q2, r2 = ned_from_world(*world_from_ned(pos, pos, q, pos))
    np.testing.assert_allclose(p2, pos, atol=1e-12)
    np.testing.assert_allclose(r2, pos, atol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(q2 * q, axis=1)), 1.0, atol=1e-12)


def test_frames_agree_with_px4s_conventions():
    # level, nose north: PX4's identity quaternion; in ENU the nose points along +y (yaw pi/2)
    p, v, eta, w = world_from_ned([[1.0, 2.0, -3.0]], [[0.5, 0.0, -1.0]], [[1.0, 0, 0, 0]],
                                  [[0.1, 0.2, 0.3]])
    np.testing.assert_allclose(p, [[2.0, 1.0, 3.0]])      # 3 m up, 1 m north, 2 m east
    np.testing.assert_allclose(v, [[0.0, 0.5, 1.0]])      # north and climbing
    np.testing.assert_allclose(eta, [[0.0, 0.0, math.pi / 2]], atol=1e-12)
    np.testing.assert_allclose(w, [[0.1, -0.2, -0.3]])    # FRD -> FLU
    # nose east (PX4 heading +90 deg) is ENU yaw 0; a right roll in FRD is a right roll
    # (negative about FLU x's ... same x axis) in FLU: the thrust axis tilts to the right
    half = math.pi / 4
    _, _, eta, _ = world_from_ned(None, None, [[math.cos(half), 0, 0, math.sin(half)]])
    np.testing.assert_allclose(eta, [[0.0, 0.0, 0.0]], atol=1e-12)
    roll = 0.3
    q_roll = [[math.cos(roll / 2), math.sin(roll / 2), 0, 0]]      # nose north, right wing down
    _, _, eta, _ = world_from_ned(None, None, q_roll)
    r3 = rotation(eta[0]) @ [0, 0, 1]
    assert r3[0] > 0.25  # thrust tilts east, to the vehicle's right
    # thrust: PX4's -T_z / T_hover * m g, both ways
    f = np.array([0.0, 5.0, 9.81, 20.0])
    np.testing.assert_allclose(thrust_from_normalized(normalized_from_thrust(f, 0.4, 1.2, 9.81),
                                                      0.4, 1.2, 9.81), f)
    assert normalized_from_thrust(1.2 * 9.81, 0.4, 1.2, 9.81) == pytest.approx(-0.4)


def test_quaternions_round_trip_through_rotations():
    _, _, eta, _ = random_states(300, 3)
    R = rotation(eta)
    q = rotation_to_quaternion(R)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    assert np.all(q[:, 0] >= 0)
    np.testing.assert_allclose(quaternion_to_rotation(q), R, atol=1e-12)


# -- the simulator's own logs ----------------------------------------------------------------

@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """The small D_meta's conditions flown and written as ULogs, noise-free and noisy."""
    root = tmp_path_factory.mktemp("logs")
    return {noise: write_flight_logs(str(root / noise), SMALL, PARAMS, noise, progress=False)
            for noise in ("none", "campaign")}


@pytest.fixture(scope="module")
def topics():
    """One small flight's topics (noise-free, no lag), for logs built to be bad."""
    return simulated_topics(ONE_FLIGHT, PARAMS, np.zeros(12), 0.0, np.random.default_rng(1))


def _one_flight():
    """The two segments of one condition (6 m/s), the truth."""
    segs = []
    for i, _, seg, signals in flights(replace(SMALL, train_speeds=(6.0, 0.0), test_speeds=()),
                                      PARAMS, np.random.default_rng(0)):
        if i > 0:
            break
        segs.append({**signals, "noise": np.zeros_like(signals["state"])})
    return segs


ONE_FLIGHT = _one_flight()


def test_simulated_logs_give_back_the_known_force(logs):
    paths = [log.path for log in logs["none"]]
    labels = [log.label for log in logs["none"]]
    # no trim: the segments' very ends count too (no sample on the ground leaks in)
    dataset, notes = dataset_from_logs(paths, "ulog", labels, ["wind-4"], PARAMS,
                                       LogOptions(trim=0.0))
    assert notes == []
    assert dataset.labels == ("wind-0", "wind-8", "wind-4")
    assert dataset.train_conditions == [0, 1] and dataset.test_conditions == [2]
    # both segments of each condition, 100 Hz, time from 0 within each segment
    for c in range(3):
        r = dataset.rows(c)
        assert set(dataset.segment[r]) == {0, 1}
        assert np.allclose(np.diff(dataset.time[r][dataset.segment[r] == 0]), 0.01)
    rmse = residual_rmse(dataset)
    assert rmse <= 0.1, rmse
    # the force is not trivially small: the residual carries it
    assert np.sqrt(np.mean(np.sum(dataset.true_force ** 2, axis=1))) > 0.3
    noisy, _ = dataset_from_logs([log.path for log in logs["campaign"]], "ulog",
                                 [log.label for log in logs["campaign"]], ["wind-4"], PARAMS)
    assert residual_rmse(noisy) > 2 * rmse  # the noise shows (and is reported, not hidden)


def test_a_noise_free_log_holds_the_simulated_states(topics, tmp_path):
    path = str(tmp_path / "flight.ulg")
    write_simulated_ulog(path, topics)
    record = read_ulog(path, PARAMS)
    # the first segment starts after GROUND_TIME on the ground; the ULog's float32 carries
    # the truth to ~1e-6 relative
    truth = ONE_FLIGHT[0]
    for sig, cols in ((record.position, slice(0, 3)), (record.velocity, slice(3, 6)),
                      (record.attitude, slice(6, 9)), (record.rates, slice(9, 12))):
        t = sig.time - GROUND_TIME
        inside = (t >= 0) & (t <= truth["time"][-1])
        assert inside.sum() > 100
        x = np.column_stack([np.interp(t[inside], truth["time"], truth["state"][:, j])
                             for j in range(12)])[:, cols]
        np.testing.assert_allclose(sig.values[inside], x, atol=2e-5)
    t = record.thrust.time - GROUND_TIME
    inside = (t >= 0) & (t <= truth["time"][-1])
    np.testing.assert_allclose(record.thrust.values[inside, 0],
                               np.interp(t[inside], truth["time"], truth["input"][:, 0]),
                               rtol=1e-6)
    up = record.airborne.values[:, 0] > 0.5
    assert record.airborne.time[up][0] == pytest.approx(GROUND_TIME)


def test_the_cli_turns_logs_into_a_dataset_train_reads(logs, tmp_path, capsys):
    out = tmp_path / "D.npz"
    paths = [log.path for log in logs["campaign"]]
    rc = main(["dataset", "ulog", *paths, "--output", str(out), "--condition", "a", "a", "b",
               "--held-out", "b", "--mass", "1.0"])
    assert rc == 0
    text = capsys.readouterr().out
    assert rc == 0 and "y-f rmse N" in text and f"wrote {out}" in text
    d = MetaDataset.load(str(out))
    assert d.labels == ("a", "b") and d.held_out == (1,) and d.config is None
    assert set(np.unique(d.segment[d.rows(0)])) == {0, 1, 2, 3}  # two files' segments, numbered on
    assert d.provenance["mass"] == 1.0 and len(d.provenance["files"]) == 3
    from drake_mlmpc.report.glossary import DATASET_TABLE
    assert all(column in text for column in DATASET_TABLE)
    # one training condition is not enough for DAIML: refused in one line
    model = tmp_path / "model.npz"
    capsys.readouterr()
    assert main(["train", "--dataset", str(out), "--output", str(model), "--steps", "20"]) == 1
    assert "at least two training conditions, got ['a']" in capsys.readouterr().err
    assert not model.exists()
    # train --dataset reads it: phi trained on the logs' two training conditions
    assert main(["dataset", "ulog", *paths, "--output", str(out), "--condition", "a", "b",
                 "c", "--held-out", "c"]) == 0
    assert main(["train", "--dataset", str(out), "--output", str(model), "--steps", "20",
                 "--restarts", "2"]) == 0
    text = capsys.readouterr().out
    assert "held-out" in text and "   c" in text and f"wrote {model}" in text
    from drake_mlmpc.learning.basis import load_model
    trained = load_model(str(model))
    assert trained.metadata["dataset"]["trained_on"] == ["a", "b"]
    # two restarts (training seeds 0 and 1); the one kept has the lower held-out MSE on y
    tried = trained.metadata["restarts"]
    assert [r["seed"] for r in tried] == [0, 1]
    kept = min(tried, key=lambda r: r["held_out_mse_y"])
    assert trained.metadata["training"]["seed"] == kept["seed"] and "<- kept" in text
    # restarts choose on held-out conditions: a data set without any is refused
    assert main(["dataset", "ulog", *paths, "--output", str(out)]) == 0
    capsys.readouterr()
    assert main(["train", "--dataset", str(out), "--output", str(model), "--steps", "5",
                 "--restarts", "2"]) == 1
    assert "holds none out" in capsys.readouterr().err


def test_export_writes_phi_as_onnx_equal_to_numpy(tmp_path, capsys):
    pytest.importorskip("onnxruntime")
    from drake_mlmpc.learning.basis import SHIPPED_MODEL, load_shipped_model
    from drake_mlmpc.learning.onnx_export import max_difference
    out = tmp_path / "phi.onnx"
    assert main(["export", "--onnx", SHIPPED_MODEL, str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    p, v, eta, _ = random_states(200, 7)
    states = np.column_stack([np.abs(p), 5 * v, eta])
    assert max_difference(load_shipped_model(), str(out), states, np.zeros((200, 6))) <= 1e-6
    rc = main(["export", "--onnx", str(tmp_path / "absent.npz"), str(out)])
    assert rc == 1 and "absent.npz" in capsys.readouterr().err


# -- bad input: one line, exit 1, nothing written ----------------------------------------------

def _without(topics, name):
    return [t for t in topics if t.name != name]


def _edited(topics, name, edit):
    """``topics`` with topic ``name``'s data replaced by ``edit(data, times)`` (a copy of
    its fields, and its sample times [s])."""
    return [Topic(t.name, t.fields, edit(dict(t.data), t.data["timestamp"].astype(float) * 1e-6))
            if t.name == name else t for t in topics]


def _with_status(topics, **fields):
    return _edited(topics, "vehicle_status", lambda d, t: {
        **d, **{k: np.full(len(t), v) for k, v in fields.items()}})


def _landed_throughout(topics):
    return _edited(topics, "vehicle_land_detected", lambda d, t: {
        **d, "landed": np.ones(len(t), bool), "maybe_landed": np.ones(len(t), bool)})


def _kept(data, keep):
    return {k: np.asarray(v)[keep] for k, v in data.items()}


def _with_gap(topics, name, start, length):
    return _edited(topics, name, lambda d, t: _kept(d, (t < start) | (t > start + length)))


def _bad_logs(topics, root):
    """{case: (path, expected text)}."""
    cases = {}

    def write(name, tops, parameters=None):
        path = str(root / f"{name}.ulg")
        write_ulog(path, tops, parameters={"MAV_TYPE": 2} if parameters is None else parameters)
        return path

    good = write("good", topics)
    cases["missing topic"] = (write("no_attitude", _without(topics, "vehicle_attitude")),
                              "no vehicle_attitude topic")
    cases["missing thrust"] = (write("no_thrust", _without(topics, "vehicle_thrust_setpoint")),
                               "no vehicle_thrust_setpoint topic (nor actuator_controls_0)")
    data = open(good, "rb").read()
    truncated = root / "truncated.ulg"
    truncated.write_bytes(data[: len(data) // 2 + 7])
    cases["truncated"] = (str(truncated), "the ULog file is truncated: its message at byte")
    corrupt = root / "corrupt.ulg"
    middle = len(data) // 2
    corrupt.write_bytes(data[:middle] + bytes(range(256)) * 4 + data[middle:])
    cases["corrupt"] = (str(corrupt), "corrupt")
    garbage = root / "garbage.ulg"
    garbage.write_bytes(b"not a log at all" * 20)
    cases["not a ULog"] = (str(garbage), "not a readable ULog file")
    cases["fixed wing"] = (write("plane", _with_status(topics, system_type=1),
                                 {"MAV_TYPE": 1}), "MAV_TYPE 1 (fixed wing) is not a multicopter")
    cases["VTOL"] = (write("vtol", topics, {"MAV_TYPE": 22}), "MAV_TYPE 22 (VTOL fixed rotor)")
    cases["no flight"] = (write("landed", _landed_throughout(topics)), "no airborne segment")
    cases["time gap"] = (write("gap", _with_gap(topics, "vehicle_local_position", 4.0, 0.5)),
                         "vehicle_local_position has no sample for")
    cases["missing file"] = (str(root / "absent.ulg"), "no such file")
    return good, cases


def test_every_bad_log_is_refused_in_one_line_and_nothing_is_written(topics, tmp_path, capsys):
    good, cases = _bad_logs(topics, tmp_path)
    out = tmp_path / "D.npz"
    assert main(["dataset", "ulog", good, "--output", str(out)]) == 0
    os.remove(out)
    capsys.readouterr()
    for case, (path, expected) in cases.items():
        rc = main(["dataset", "ulog", good, path, "--output", str(out)])
        err = capsys.readouterr().err
        assert rc == 1, case
        assert expected in err, (case, err)
        assert len(err.strip().splitlines()) == 1, (case, err)
        assert os.path.basename(path) in err or path in err, (case, err)
        assert not out.exists(), case


def test_a_gap_can_be_split_instead(topics, tmp_path):
    path = str(tmp_path / "gap.ulg")
    write_ulog(path, _with_gap(topics, "vehicle_local_position", 3.6, 0.3),
               parameters={"MAV_TYPE": 2})
    dataset, notes = dataset_from_logs([path], "ulog", options=LogOptions(on_gap="split"))
    assert len(notes) == 1 and "dropped a 0.3" in notes[0] and "vehicle_local_position" in notes[0]
    # the ground segment became two pieces, none of them spanning the gap
    assert len(np.unique(dataset.segment)) == 3
    with pytest.raises(FlightLogError, match="refused"):
        dataset_from_logs([path], "ulog")


def _every(topics, name, k):
    """``name`` kept at every k-th sample (a sparser logging rate)."""
    return _edited(topics, name, lambda d, t: _kept(d, slice(None, None, k)))


def test_the_hover_thrust_can_be_given_and_sparse_signals_are_noted(topics, tmp_path, capsys):
    path = str(tmp_path / "flight.ulg")
    write_simulated_ulog(path, topics)
    base = read_ulog(path, PARAMS)
    given = read_ulog(path, PARAMS, hover_thrust=0.9)
    np.testing.assert_allclose(given.thrust.values, base.thrust.values * 0.45 / 0.9, rtol=1e-6)
    with pytest.raises(ValueError, match="hover thrust must be in"):
        read_ulog(path, PARAMS, hover_thrust=1.5)
    # PX4 logs the estimate as NaN, not valid, until it has converged: those are skipped
    converging = _edited(topics, "hover_thrust_estimate", lambda d, t: {
        **d, "hover_thrust": np.where(t < 1.0, np.nan, 0.45),
        "valid": (t >= 1.0).astype(np.uint8)})
    late = str(tmp_path / "converging.ulg")
    write_simulated_ulog(late, converging)
    np.testing.assert_allclose(read_ulog(late, PARAMS).thrust.values, base.thrust.values)
    # PX4's default profile logs the local position at 10 Hz: y then averages over 0.1 s
    sparse = str(tmp_path / "sparse.ulg")
    write_simulated_ulog(sparse, _every(topics, "vehicle_local_position", 5))
    _, notes = dataset_from_logs([sparse], "ulog")
    assert any("vehicle_local_position is logged every 100 ms" in n for n in notes), notes
    _, notes = dataset_from_logs([sparse], "ulog", options=LogOptions(fd_half_window=5))
    assert notes == []
    rc = main(["dataset", "csv", path, "--hover-thrust", "0.5", "--output",
               str(tmp_path / "D.npz")])
    assert rc == 1 and "--hover-thrust is for PX4 logs" in capsys.readouterr().err


def test_the_land_detectors_first_stage_ends_a_segment(topics, tmp_path):
    """Ground contact (stage 1) already ends the airborne interval: at touch-down the
    residual carries the ground's reaction, which no disturbance model should learn."""
    out = _edited(topics, "vehicle_land_detected", lambda d, t: {
        **d, "ground_contact": (t > 4.0) & ~np.asarray(d["landed"], bool)})
    path = str(tmp_path / "contact.ulg")
    write_simulated_ulog(path, out)
    intervals = airborne_intervals(read_ulog(path, PARAMS), trim=0.0)
    # from the first sample of every signal after take-off (topics at 50-100 Hz) ...
    assert GROUND_TIME <= intervals[0][0] <= GROUND_TIME + 0.03
    # ... to the contact, at the land detector's next sample after 4 s (it runs at 2 Hz)
    assert intervals[0][1] < 4.0 + 0.5


def _nan_attitude(topics, start, length):
    def edit(d, t):
        q = np.array(d["q"], dtype=float)
        q[(t > start) & (t < start + length)] = np.nan
        return {**d, "q": q}
    return _edited(topics, "vehicle_attitude", edit)


def test_nan_samples_are_dropped_and_a_long_run_of_them_is_a_gap(topics, tmp_path):
    short = str(tmp_path / "short.ulg")
    write_simulated_ulog(short, _nan_attitude(topics, 3.0, 0.05))
    d, _ = dataset_from_logs([short], "ulog")
    assert np.all(np.isfinite(d.residual)) and np.all(np.isfinite(d.state))
    long = str(tmp_path / "long.ulg")
    write_simulated_ulog(long, _nan_attitude(topics, 3.0, 0.4))
    with pytest.raises(FlightLogError, match="vehicle_attitude has no sample for"):
        dataset_from_logs([long], "ulog")


def test_older_logs_read_through_their_own_topics(topics, tmp_path):
    """actuator_controls_0 (positive up) + MPC_THR_HOVER, sensor_combined's gyro, and no land
    detector (armed and above the start) give the same data set."""
    new = str(tmp_path / "new.ulg")
    write_simulated_ulog(new, topics)
    old_topics = []
    for t in topics:
        if t.name == "vehicle_thrust_setpoint":
            t = Topic("actuator_controls_0", (("uint64_t", "timestamp"),
                                              ("uint64_t", "timestamp_sample"),
                                              ("float[8]", "control")),
                      {"timestamp": t.data["timestamp"],
                       "timestamp_sample": t.data["timestamp_sample"],
                       "control": np.column_stack([np.zeros((len(t.data["xyz"]), 3)),
                                                   -t.data["xyz"][:, 2],
                                                   np.zeros((len(t.data["xyz"]), 4))])})
        elif t.name == "vehicle_angular_velocity":
            t = Topic("sensor_combined", (("uint64_t", "timestamp"), ("float[3]", "gyro_rad")),
                      {"timestamp": t.data["timestamp"], "gyro_rad": t.data["xyz"]})
        elif t.name in ("hover_thrust_estimate", "vehicle_land_detected"):
            continue
        old_topics.append(t)
    old = str(tmp_path / "old.ulg")
    write_simulated_ulog(old, old_topics)
    a, b = read_ulog(new, PARAMS), read_ulog(old, PARAMS)
    np.testing.assert_allclose(b.thrust.values, a.thrust.values, rtol=1e-6)
    np.testing.assert_allclose(b.rates.values, a.rates.values)
    da, _ = to_dataset([a], ["x"], PARAMS)
    db, _ = to_dataset([b], ["x"], PARAMS)
    # the fallback's airborne test (0.2 m above the start) cuts a little differently
    assert 0.5 < len(db.time) / len(da.time) <= 1.05, len(db.time) / len(da.time)
    assert residual_rmse(db) < 0.1


# -- CSV ---------------------------------------------------------------------------------------

def _uniform(record: FlightRecord) -> FlightRecord:
    """The record on one 100 Hz time base (what a motion-capture CSV holds)."""
    t = np.arange(record.position.time[0], record.position.time[-1], 0.01)
    r = resample(record, t)
    air = np.interp(t, record.airborne.time, record.airborne.values[:, 0]) > 0.5
    s = r["state"]
    return FlightRecord("csv", Signal(t, s[:, 0:3]), Signal(t, s[:, 3:6]), Signal(t, s[:, 6:9]),
                        Signal(t, s[:, 9:12]), Signal(t, r["input"][:, 0]), Signal(t, air),
                        Signal(t, r["surface"]), Signal(t, r["true_force"]))


def test_csv_shares_everything_but_the_parsing(topics, tmp_path):
    path = str(tmp_path / "flight.ulg")
    write_simulated_ulog(path, topics)
    record = _uniform(read_ulog(path, PARAMS))
    csv_path = str(tmp_path / "flight.csv")
    write_csv(csv_path, record)
    back = read_csv(csv_path)
    np.testing.assert_allclose(back.attitude.values, record.attitude.values, atol=1e-7)
    a, _ = to_dataset([record], ["x"], PARAMS)
    b, _ = dataset_from_logs([csv_path], "csv", ["x"], params=PARAMS)
    np.testing.assert_allclose(b.residual, a.residual, atol=1e-5)
    assert residual_rmse(b) < 0.1


@pytest.mark.parametrize("edit, expected", [
    (lambda h, rows: (h.replace("thrust,", "f,"), rows), "no column 'thrust'"),
    (lambda h, rows: (h, [",".join(c if i != 4 else "abc" for i, c in
                                   enumerate(rows[0].split(",")))] + rows[1:]),
     "row 2, column 'vx': 'abc' is not a number"),
    (lambda h, rows: (h, [rows[0], rows[0]] + rows[2:]), "time is not increasing at row 3"),
])
def test_a_bad_csv_is_refused_in_one_line(topics, tmp_path, capsys, edit, expected):
    path = str(tmp_path / "flight.ulg")
    write_simulated_ulog(path, topics)
    csv_path = tmp_path / "flight.csv"
    write_csv(str(csv_path), _uniform(read_ulog(path, PARAMS)))
    lines = csv_path.read_text().splitlines()
    header, rows = edit(lines[0], lines[1:])
    csv_path.write_text("\n".join([header] + rows) + "\n")
    out = tmp_path / "D.npz"
    rc = main(["dataset", "csv", str(csv_path), "--output", str(out)])
    err = capsys.readouterr().err
    assert rc == 1 and expected in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_a_csv_without_the_force_leaves_it_unknown(tmp_path):
    t = np.arange(0, 3, 0.01)
    n = len(t)
    header = "time,x,y,z,vx,vy,vz,qw,qx,qy,qz,thrust"
    rows = np.column_stack([t, np.zeros(n), np.zeros(n), np.ones(n), np.zeros((n, 3)),
                            np.ones(n), np.zeros((n, 3)), np.full(n, 9.81)])
    path = tmp_path / "hover.csv"
    np.savetxt(path, rows, delimiter=",", header=header, comments="")
    d, _ = dataset_from_logs([str(path)], "csv", params=PARAMS, options=LogOptions(trim=0.0))
    assert np.all(np.isnan(d.true_force))
    np.testing.assert_allclose(d.residual, 0.0, atol=1e-9)  # a hover at m g: no disturbance
    assert d.labels == ("hover",)

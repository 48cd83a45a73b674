"""The ULog writer (drake_mlmpc.flightlogs.ulog_format), checked by reading its files back
with pyulog, and pinning what pyulog 1.3.0 does with truncated, corrupt and foreign files."""

import ast
import os
import struct

import numpy as np
import pytest
from pyulog import ULog
from pyulog.exceptions import ULogException

from drake_mlmpc.flightlogs import ulog_format
from drake_mlmpc.flightlogs.ulog_format import ULOG_TYPES, Topic, write_ulog

TS = ("uint64_t", "timestamp")


def _frames(raw: bytes):
    """(offset, type, payload) of every message after the 16-byte header."""
    pos, out = 16, []
    while pos < len(raw):
        size, kind = struct.unpack_from("<HB", raw, pos)
        out.append((pos, chr(kind), raw[pos + 3:pos + 3 + size]))
        pos += 3 + size
    assert pos == len(raw)
    return out


def _attitude(n=6, multi_id=0, t0=1000, dt=4000):
    rng = np.random.default_rng(multi_id)
    return Topic("vehicle_attitude",
                 (TS, ("float[4]", "q"), ("double", "yaw"), ("int32_t", "count"),
                  ("uint8_t", "mode"), ("bool", "valid"), ("int64_t", "big"), ("char[3]", "tag")),
                 {"timestamp": t0 + dt * np.arange(n), "q": rng.normal(size=(n, 4)),
                  "yaw": rng.normal(size=n), "count": np.arange(n) - 3,
                  "mode": np.full(n, 200), "valid": np.arange(n) % 2 == 0,
                  "big": -(2 ** 40) * np.arange(n),
                  "tag": np.tile(np.frombuffer(b"abc", np.uint8), (n, 1))},
                 multi_id=multi_id)


def _gyro(n=20, dt=1000):
    return Topic("sensor_gyro", (TS, ("float", "x"), ("uint16_t", "id")),
                 {"timestamp": dt * np.arange(n) + 1, "x": np.linspace(-1, 1, n),
                  "id": np.arange(n) * 1000})


def _write(tmp_path, topics, **kwargs):
    path = str(tmp_path / "log.ulg")
    write_ulog(path, topics, **kwargs)
    return path


def test_the_module_is_numpy_and_stdlib_only():
    tree = ast.parse(open(ulog_format.__file__).read())
    imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert not any("pyulog" in m for m in imported)
    assert set(ULOG_TYPES) == {"int8_t", "uint8_t", "int16_t", "uint16_t", "int32_t", "uint32_t",
                               "int64_t", "uint64_t", "float", "double", "bool", "char"}


def test_pyulog_reads_back_topics_instances_fields_and_values(tmp_path):
    topics = [_attitude(multi_id=0), _attitude(n=4, multi_id=1, t0=1500), _gyro()]
    path = _write(tmp_path, topics, start_timestamp=123)
    log = ULog(path)
    assert not log.file_corruption and log.start_timestamp == 123
    assert sorted((d.name, d.multi_id) for d in log.data_list) == [
        ("sensor_gyro", 0), ("vehicle_attitude", 0), ("vehicle_attitude", 1)]
    assert log.message_formats["vehicle_attitude"].fields[:2] == [
        ("uint64_t", 0, "timestamp"), ("float", 4, "q")]
    for topic in topics:
        got = log.get_dataset(topic.name, topic.multi_id).data
        expected_names = []
        for ulog_type, name in topic.fields:
            base, _, k = ulog_type.partition("[")
            values = np.asarray(topic.data[name])
            if k:
                columns = [(f"{name}[{i}]", values[:, i]) for i in range(int(k[:-1]))]
            else:
                columns = [(name, values)]
            for column, want in columns:
                expected_names.append(column)
                if base == "float":  # float32 rounding, exactly
                    np.testing.assert_array_equal(got[column], want.astype(np.float32))
                elif base in ("bool", "char"):  # pyulog reads both as int8
                    np.testing.assert_array_equal(got[column], want.astype(np.int8))
                else:
                    assert got[column].dtype == np.dtype(ULOG_TYPES[base])
                    np.testing.assert_array_equal(got[column], want)
        assert list(got) == expected_names
    assert log.last_timestamp == max(int(t.data["timestamp"][-1]) for t in topics)


def test_parameters_info_and_logged_messages(tmp_path):
    path = _write(tmp_path, [_gyro()],
                  parameters={"SYS_AUTOSTART": 4001, "MPC_XY_VEL_MAX": 12.1, "NEG": -7,
                              "ONE": 1.0},
                  info={"sys_name": "PX4", "ver_hw": "SITL ü", "ver_sw_release": 0x010E00FF,
                        "big": 2 ** 40, "mass": 1.2345678901},
                  messages=[(15000, 4, "low battery"), (0, 6, "armed"), (15000, 3, "same t")])
    log = ULog(path)
    params = log.initial_parameters
    assert params == {"SYS_AUTOSTART": 4001, "MPC_XY_VEL_MAX": float(np.float32(12.1)),
                      "NEG": -7, "ONE": 1.0}
    assert type(params["SYS_AUTOSTART"]) is int and type(params["NEG"]) is int
    assert type(params["ONE"]) is float and type(params["MPC_XY_VEL_MAX"]) is float
    assert log.msg_info_dict == {"sys_name": "PX4", "ver_hw": "SITL ü",
                                 "ver_sw_release": 0x010E00FF, "big": 2 ** 40,
                                 "mass": 1.2345678901}
    assert log.get_version_info() == (1, 14, 0, 255)
    # The level is stored as the ASCII digit, as PX4 writes it; stable order on ties.
    assert [(m.timestamp, m.log_level, m.log_level_str(), m.message)
            for m in log.logged_messages] == [(0, ord("6"), "INFO", "armed"),
                                              (15000, ord("4"), "WARNING", "low battery"),
                                              (15000, ord("3"), "ERROR", "same t")]


def test_layout_header_flags_definitions_then_interleaved_data(tmp_path):
    slow = Topic("slow", (TS, ("float", "v")), {"timestamp": [0, 10000, 20000], "v": [1, 2, 3]})
    fast = _gyro(n=25, dt=1000)  # timestamps 1, 1001, ..., 24001
    tie = Topic("tie", (TS,), {"timestamp": [10000]})  # ties with slow's 10000: after it
    path = _write(tmp_path, [slow, fast, tie], parameters={"P": 1}, info={"k": "v"},
                  start_timestamp=5, messages=[(10000, 6, "m")])
    raw = open(path, "rb").read()
    assert raw[:16] == b"ULog\x01\x12\x35\x01" + struct.pack("<Q", 5)
    frames = _frames(raw)
    kinds = "".join(k for _, k, _ in frames)
    assert frames[0][0] == 16 and len(frames[0][2]) == 40 and frames[0][2] == bytes(40)
    assert kinds.startswith("BIPFFFAAA") and set(kinds[9:]) == {"D", "L"}
    assert [p[3:].decode() for _, k, p in frames if k == "A"] == ["slow", "sensor_gyro", "tie"]
    stream = []
    for _, kind, payload in frames[9:]:
        if kind == "D":
            msg_id, stamp = struct.unpack_from("<HQ", payload)
            stream.append((stamp, ["slow", "sensor_gyro", "tie"][msg_id]))
        else:
            stream.append((struct.unpack_from("<Q", payload, 1)[0], "log"))
    assert [s for s, _ in stream] == sorted(s for s, _ in stream)
    assert stream[:3] == [(0, "slow"), (1, "sensor_gyro"), (1001, "sensor_gyro")]
    i = stream.index((10000, "slow"))
    assert stream[i:i + 4] == [(10000, "slow"), (10000, "tie"), (10000, "log"),
                               (10001, "sensor_gyro")]
    log = ULog(path)
    assert [len(d.data["timestamp"]) for d in log.data_list] == [25, 3, 1]
    assert os.listdir(tmp_path) == ["log.ulg"]  # no temporary file left beside it


def test_equal_timestamps_within_a_topic_and_an_empty_topic(tmp_path):
    same = Topic("same", (TS, ("int8_t", "v")), {"timestamp": [5, 5, 6], "v": [-1, 2, 3]})
    empty = Topic("empty", (TS, ("float", "v")), {"timestamp": np.zeros(0, np.uint64),
                                                  "v": np.zeros(0)})
    log = ULog(_write(tmp_path, [same, empty]))
    np.testing.assert_array_equal(log.get_dataset("same").data["v"], [-1, 2, 3])
    assert "empty" in log.message_formats  # pyulog lists no data set without samples
    assert [d.name for d in log.data_list] == ["same"]


def _bad(**change):
    base = dict(name="t", fields=(TS, ("float[2]", "q")),
                data={"timestamp": [1, 2, 3], "q": np.zeros((3, 2))})
    base.update(change)
    return Topic(**base)


@pytest.mark.parametrize("topics, kwargs, named", [
    ([_bad(fields=(("float", "x"), TS), data={"x": [0.0], "timestamp": [1]})], {}, "'x'"),
    ([_bad(fields=(("uint32_t", "timestamp"),), data={"timestamp": [1]})], {}, "uint32_t"),
    ([_bad(fields=(TS, ("float16", "q")))], {}, "'float16'"),
    ([_bad(fields=(TS, ("float[0]", "q")))], {}, r"'float\[0\]'"),
    ([_bad(data={"timestamp": [1, 2, 3]})], {}, "'q' is missing"),
    ([_bad(data={"timestamp": [1, 2, 3], "q": np.zeros((3, 2)), "w": [1]})], {}, "'w'"),
    ([_bad(data={"timestamp": [1, 2, 3], "q": np.zeros((3, 3))})], {}, r"\(3, 3\)"),
    ([_bad(data={"timestamp": [1, 2, 3], "q": np.zeros((2, 2))})], {}, r"\(2, 2\)"),
    ([_bad(data={"timestamp": [1, 2, 3], "q": np.zeros(3)})], {}, r"\(3,\)"),
    ([_bad(data={"timestamp": [1, 30, 20], "q": np.zeros((3, 2))})], {}, "30 -> 20"),
    ([_bad(data={"timestamp": [-1, 2, 3], "q": np.zeros((3, 2))})], {}, r"\[-1, 3\]"),
    ([_bad(data={"timestamp": [1.5, 2, 3], "q": np.zeros((3, 2))})], {}, "float64"),
    ([_bad(fields=(TS, ("uint8_t", "m")), data={"timestamp": [1], "m": [256]})], {},
     r"\[256, 256\] exceed uint8_t"),
    ([_bad(fields=(TS, ("bool", "b")), data={"timestamp": [1], "b": [2]})], {},
     r"\[2, 2\] exceed bool"),
    ([_bad(fields=(TS, ("float", "q"), ("float", "q")))], {}, "'q' is duplicated"),
    ([_bad(fields=(TS, ("float", "_padding0")),
           data={"timestamp": [1], "_padding0": [0.0]})], {}, "'_padding0'"),
    ([_bad(fields=(TS, ("float", "a b")), data={"timestamp": [1], "a b": [0.0]})], {}, "'a b'"),
    ([_bad(name="bad:name")], {}, "'bad:name'"),
    ([_bad(multi_id=256)], {}, "multi_id 256"),
    ([_bad(), _bad()], {}, "'t' with multi_id 0 is given twice"),
    ([_bad(), _bad(multi_id=1, fields=(TS, ("double[2]", "q")))], {}, r"'double\[2\]'"),
    ([], {"parameters": {"MAX": 2 ** 31}}, "2147483648"),
    ([], {"parameters": {"NAME": "text"}}, "'text'"),
    ([], {"parameters": {"FLAG": True}}, "True"),
    ([], {"parameters": {"BAD NAME": 1}}, "'BAD NAME'"),
    ([], {"info": {"huge": 2 ** 63}}, str(2 ** 63)),
    ([], {"info": {"list": [1]}}, r"\[1\]"),
    ([], {"messages": [(1, 8, "x")]}, r"\(1, 8, 'x'\)"),
    ([], {"messages": [(-5, 3, "x")]}, "timestamp -5"),
    ([], {"start_timestamp": -1}, "start_timestamp -1"),
])
def test_invalid_input_raises_naming_the_value_and_writes_nothing(tmp_path, topics, kwargs,
                                                                   named):
    path = tmp_path / "log.ulg"
    path.write_bytes(b"previous")
    with pytest.raises(ValueError, match=named):
        write_ulog(str(path), topics, **kwargs)
    assert path.read_bytes() == b"previous" and os.listdir(tmp_path) == ["log.ulg"]


def test_a_sample_too_large_for_one_message_is_refused(tmp_path):
    topic = Topic("wide", (TS, ("double[9000]", "v")), {"timestamp": [1],
                                                        "v": np.zeros((1, 9000))})
    with pytest.raises(ValueError, match="72010 bytes exceeds 65535"):
        write_ulog(str(tmp_path / "log.ulg"), [topic])


# What pyulog 1.3.0 does with damaged files (pinned, so that a reader built on it knows
# what it must check itself).

@pytest.fixture
def good(tmp_path):
    slow = Topic("slow", (TS, ("double", "v")), {"timestamp": np.arange(5) * 200 + 50,
                                                 "v": np.arange(5.0)})
    path = _write(tmp_path, [_gyro(n=10, dt=100), slow], messages=[(150, 3, "e")])
    raw = open(path, "rb").read()
    return raw, {kind: [pos for pos, k, _ in _frames(raw) if k == kind] for kind in "FAD"}


def _read(tmp_path, raw: bytes) -> ULog:
    path = tmp_path / "damaged.ulg"
    path.write_bytes(raw)
    return ULog(str(path))


def _counts(log):
    return {d.name: len(d.data["timestamp"]) for d in log.data_list}


def test_pyulog_reads_a_file_cut_mid_message_up_to_the_cut_without_flagging_it(tmp_path, good):
    raw, at = good
    data_at = at["D"]
    assert _counts(_read(tmp_path, raw)) == {"sensor_gyro": 10, "slow": 5}
    # Cut inside the 6th data message (its payload, or its 3-byte header) or one byte
    # short of the end: no exception, the samples before the cut, file_corruption False.
    for cut in (data_at[5] + 7, data_at[5] + 2, len(raw) - 1):
        log = _read(tmp_path, raw[:cut])
        assert not log.file_corruption
        ids = [struct.unpack_from("<HBH", raw, p)[2] for p in data_at
               if p + 3 + struct.unpack_from("<H", raw, p)[0] <= cut]  # the complete ones
        assert _counts(log) == {"sensor_gyro": ids.count(0), "slow": ids.count(1)}
    assert _counts(_read(tmp_path, raw[:data_at[5] + 7])) == {"sensor_gyro": 3, "slow": 2}
    # Cut inside the definitions (a format message): flagged, no data.
    log = _read(tmp_path, raw[:at["F"][1] + 6])
    assert log.file_corruption and log.data_list == [] and list(log.message_formats) == [
        "sensor_gyro"]
    # Cut inside an add-logged message (data section): unflagged, formats but no data.
    log = _read(tmp_path, raw[:at["A"][1] + 5])
    assert not log.file_corruption and log.data_list == [] and len(log.message_formats) == 2


def test_pyulog_on_garbage_in_the_data_section(tmp_path, good, capsys):
    raw, frames = good
    at = frames["D"][6]
    # Garbage whose first bytes read as a huge size: pyulog takes it for a cut file and
    # silently drops everything after it (file_corruption stays False).
    log = _read(tmp_path, raw[:at] + b"\xde\xad\xbe\xef" * 5 + raw[at:])
    assert not log.file_corruption and _counts(log) == {"sensor_gyro": 4, "slow": 2}
    # A small message of an unknown type is skipped as a newer ULog extension: unflagged.
    log = _read(tmp_path, raw[:at] + b"\x05\x00\x99hello" + raw[at:])
    assert not log.file_corruption and _counts(log) == {"sensor_gyro": 10, "slow": 5}
    # Zeroed bytes (msg_type 0) are flagged, and the rest after them is lost.
    log = _read(tmp_path, raw[:at] + bytes(20) + raw[at + 20:])
    assert log.file_corruption and _counts(log) == {"sensor_gyro": 4, "slow": 2}
    # A data message for a msg_id never added: flagged, printed, the rest still read.
    damaged = bytearray(raw)
    damaged[at + 3] = 7
    capsys.readouterr()
    log = _read(tmp_path, bytes(damaged))
    assert log.file_corruption and sum(_counts(log).values()) == 14
    assert "no subscription found for message id 7" in capsys.readouterr().out


def test_pyulog_raises_on_a_bad_magic_an_empty_or_short_file(tmp_path, good):
    raw, _ = good
    with pytest.raises(ULogException, match=r"^Invalid file format \(Failed to parse header\)$"):
        _read(tmp_path, b"XLog" + raw[4:])
    for short in (b"", raw[:5], raw[:15]):
        with pytest.raises(ULogException, match=r"^Invalid file format \(Header too short\)$"):
            _read(tmp_path, short)
    # The bare 16-byte header is a valid, empty log.
    log = _read(tmp_path, raw[:16])
    assert not log.file_corruption and log.data_list == [] and log.message_formats == {}


def test_pyulog_raises_oserror_on_a_huge_size_in_the_definitions(tmp_path, good):
    # 0xFFFF bytes of an unknown type 0xFF: pyulog seeks back before the file's start,
    # which a real file refuses (an io.BytesIO would clamp, and pyulog would loop forever).
    raw, frames = good
    with pytest.raises(OSError, match="Invalid argument"):
        _read(tmp_path, raw[:frames["F"][0]] + b"\xff" * 9 + raw[frames["F"][0]:])

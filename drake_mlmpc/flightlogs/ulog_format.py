"""A small writer of PX4 ULog files (https://docs.px4.io/main/en/dev_log/ulog_file_format.html).

:func:`write_ulog` writes a version-1 ULog file, little endian throughout:

* the 16-byte header (magic ``ULog\\x01\\x12\\x35``, version 1, start timestamp [us]);
* the definitions section: the flag bits ``'B'`` (first, all flags zero, no appended data),
  one info ``'I'`` per key (``str`` -> ``char[len]``, ``int`` -> ``int32_t`` or, if it does
  not fit, ``int64_t``, ``float`` -> ``double``), one parameter ``'P'`` per name (``int`` ->
  ``int32_t``, ``float`` -> ``float``) and one format ``'F'`` per topic name;
* the data section: one add-logged ``'A'`` per (topic name, multi_id), msg_id 0, 1, ... in
  the order given, then every data ``'D'`` sample of every topic and every logged string
  ``'L'`` merged in timestamp order (stable: ties keep the order of ``topics``, then of
  ``messages``). A logged message's level 0-7 is stored as the ASCII digit ``'0'``-``'7'``,
  as PX4's logger does (pyulog's ``log_level`` is then ``ord('0') + level``).

Formats are written unpadded (the spec allows it, pyulog reads it). Left out: multi info
``'M'``, default parameters ``'Q'``, changed parameters, nested types, remove-logged ``'R'``,
sync ``'S'``, dropouts ``'O'``, tagged logging ``'C'`` and appended data. Everything is
validated before anything is written, and the file appears atomically.
"""

from __future__ import annotations

import numbers
import re
import struct
from dataclasses import dataclass
from typing import Dict, List, Mapping, Sequence, Tuple, Union

import numpy as np

from ..core.files import atomic_path

#: ULog basic type -> numpy dtype of its little-endian encoding.
ULOG_TYPES: Dict[str, str] = {
    "int8_t": "i1", "uint8_t": "u1", "int16_t": "<i2", "uint16_t": "<u2",
    "int32_t": "<i4", "uint32_t": "<u4", "int64_t": "<i8", "uint64_t": "<u8",
    "float": "<f4", "double": "<f8", "bool": "u1", "char": "u1",
}

_MAGIC = b"ULog\x01\x12\x35"
_NAME = re.compile(r"[A-Za-z0-9_]+")
_TYPE = re.compile(r"([a-z0-9_]+)(?:\[([1-9][0-9]*)\])?")
# A 'D' message's header and msg_id, laid out as a sample's leading fields, so that a sample
# record is a whole message (the spaces keep these apart from any valid field name).
_HEAD = [("msg size", "<u2"), ("msg type", "u1"), ("msg id", "<u2")]


@dataclass(frozen=True)
class Topic:
    """One logged uORB topic instance: its message format and its samples."""

    name: str
    """The topic, e.g. ``"vehicle_local_position"``."""
    fields: Tuple[Tuple[str, str], ...]
    """(ULog type, field name) pairs, e.g. ``("float[4]", "q")``; the first must be
    ``("uint64_t", "timestamp")`` [us]."""
    data: Mapping[str, np.ndarray]
    """Per field name, shape (n,) for a scalar and (n, k) for a ``type[k]`` field."""
    multi_id: int = 0


def _message(kind: str, payload: bytes) -> bytes:
    """Prefixes ``payload`` with the 3-byte message header (size, type)."""
    if len(payload) > 0xFFFF:
        raise ValueError(f"ULog {kind!r} message of {len(payload)} bytes exceeds 65535")
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def _name(name: object, what: str) -> str:
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise ValueError(f"{what} {name!r} is not a name of letters, digits and '_'")
    return name


def _key_value(name: str, value: object, what: str, ints: Sequence[str], real: str,
               strings: bool) -> bytes:
    """The payload of an info or parameter message: key length, ``"type name"``, value.
    Integers take the first of ``ints`` they fit, reals ``real``, strings ``char[len]``."""
    _name(name, what)
    number = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
    if strings and isinstance(value, str):
        ulog_type, raw = f"char[{len(value.encode())}]", value.encode()
    elif number and isinstance(value, numbers.Integral):
        fits = [t for t in ints
                if np.iinfo(ULOG_TYPES[t]).min <= value <= np.iinfo(ULOG_TYPES[t]).max]
        if not fits:
            raise ValueError(f"{what} {name!r}: integer {value!r} fits none of {ints}")
        ulog_type, raw = fits[0], np.array(value, ULOG_TYPES[fits[0]]).tobytes()
    elif number:
        ulog_type, raw = real, np.array(value, ULOG_TYPES[real]).tobytes()
    else:
        raise ValueError(f"{what} {name!r} has a value {value!r} of unsupported type "
                         f"{type(value).__name__}")
    key = f"{ulog_type} {name}".encode()
    if len(key) > 255:
        raise ValueError(f"{what} {name!r}: key {key!r} is longer than 255 bytes")
    return bytes([len(key)]) + key + raw


def _field_type(ulog_type: str, where: str) -> Tuple[str, int]:
    """``"float[4]"`` -> ``("float", 4)``; ``"float"`` -> ``("float", 0)``."""
    m = _TYPE.fullmatch(ulog_type) if isinstance(ulog_type, str) else None
    if m is None or m.group(1) not in ULOG_TYPES:
        raise ValueError(f"{where}: unknown ULog type {ulog_type!r} (basic types: "
                         f"{', '.join(ULOG_TYPES)}, optionally as type[k])")
    return m.group(1), int(m.group(2) or 0)


def _cast(values: np.ndarray, base: str, where: str) -> np.ndarray:
    """``values`` as ``base``'s dtype; integers must be integral and in range."""
    dtype = np.dtype(ULOG_TYPES[base])
    if dtype.kind == "f":
        if values.dtype.kind not in "biuf":
            raise ValueError(f"{where}: dtype {values.dtype} is not numeric")
        return values.astype(dtype)
    low, high = (0, 1) if base == "bool" else (np.iinfo(dtype).min, np.iinfo(dtype).max)
    if values.dtype.kind not in "biu":
        raise ValueError(f"{where}: dtype {values.dtype} is not an integer dtype for {base}")
    if values.size and (values.min() < low or values.max() > high):
        raise ValueError(f"{where}: values in [{values.min()}, {values.max()}] exceed "
                         f"{base}'s range [{low}, {high}]")
    return values.astype(dtype)


def _data_messages(topic: Topic, msg_id: int) -> Tuple[np.ndarray, List[bytes]]:
    """Validates ``topic``; returns its timestamps and its ``'D'`` messages."""
    where = f"topic {topic.name!r} (multi_id {topic.multi_id})"
    if not topic.fields or tuple(topic.fields[0]) != ("uint64_t", "timestamp"):
        first = topic.fields[0] if topic.fields else None
        raise ValueError(f"{where}: first field is {first!r}, not ('uint64_t', 'timestamp')")
    parsed = [(_name(name, f"{where}: field"), *_field_type(t, f"{where}: field {name!r}"))
              for t, name in topic.fields]
    names = [name for name, _, _ in parsed]
    for name in names:
        if name.startswith("_padding") or names.count(name) > 1:
            raise ValueError(f"{where}: field {name!r} is duplicated or reserved (_padding*)")
    for name in sorted(set(topic.data) ^ set(names), key=str):
        raise ValueError(f"{where}: field {name!r} is " + (
            "missing from data" if name in names else "in data but not in the format"))
    n = (np.shape(topic.data["timestamp"]) or (0,))[0]  # a 0-d timestamp fails the shape check
    record = np.zeros(n, _HEAD + [(name, ULOG_TYPES[base], (k,) if k else ())
                                  for name, base, k in parsed])
    for (name, base, k), (ulog_type, _) in zip(parsed, topic.fields):
        values = np.asarray(topic.data[name])
        if values.shape != ((n, k) if k else (n,)):
            raise ValueError(f"{where}: field {name!r} ({ulog_type}) has shape {values.shape}, "
                             f"expected {(n, k) if k else (n,)}")
        record[name] = _cast(values, base, f"{where}: field {name!r}")
    stamps = record["timestamp"].copy()
    back = np.flatnonzero(stamps[1:] < stamps[:-1])
    if len(back):
        raise ValueError(f"{where}: timestamps decrease at sample {back[0] + 1}: "
                         f"{stamps[back[0]]} -> {stamps[back[0] + 1]}")
    size = record.itemsize - 3
    if size > 0xFFFF:
        raise ValueError(f"{where}: a sample of {size} bytes exceeds 65535")
    record["msg size"], record["msg type"], record["msg id"] = size, ord("D"), msg_id
    buf, s = record.tobytes(), record.itemsize
    return stamps, [buf[i * s:(i + 1) * s] for i in range(n)]


def _uint64(value: object, what: str) -> int:
    if not isinstance(value, numbers.Integral) or not 0 <= value < 1 << 64:
        raise ValueError(f"{what} {value!r} is not an integer in [0, 2**64)")
    return int(value)


def write_ulog(path, topics: Sequence[Topic], parameters: Mapping[str, Union[float, int]] = {},
               info: Mapping[str, Union[str, int, float]] = {}, start_timestamp: int = 0,
               messages: Sequence[Tuple[int, int, str]] = ()) -> None:
    """Writes a ULog file: header, flag bits, info, parameters (int -> int32_t, float ->
    float), one format per topic name, one add-logged message per (name, multi_id), then
    every data sample of every topic interleaved in timestamp order (stable), plus logged
    text messages (timestamp [us], log level 0-7, text).

    Raises ValueError, naming the offending value, on anything that cannot be written
    faithfully (nothing is written then)."""
    out = [_MAGIC + struct.pack("<BQ", 1, _uint64(start_timestamp, "start_timestamp")),
           _message("B", bytes(16) + struct.pack("<3Q", 0, 0, 0))]
    out += [_message("I", _key_value(k, v, "info", ("int32_t", "int64_t"), "double", True))
            for k, v in info.items()]
    out += [_message("P", _key_value(k, v, "parameter", ("int32_t",), "float", False))
            for k, v in parameters.items()]
    formats: Dict[str, Tuple[Tuple[str, str], ...]] = {}
    adds: List[bytes] = []
    stamps: List[np.ndarray] = [np.zeros(0, np.uint64)]
    records: List[bytes] = []
    seen = set()
    if len(topics) > 0x10000:
        raise ValueError(f"{len(topics)} topic instances exceed the 65536 msg_ids")
    for msg_id, topic in enumerate(topics):
        _name(topic.name, "topic name")
        fields = tuple(tuple(f) for f in topic.fields)
        if formats.setdefault(topic.name, fields) != fields:
            raise ValueError(f"topic {topic.name!r} is given with two formats: "
                             f"{formats[topic.name]} and {fields}")
        if not (isinstance(topic.multi_id, numbers.Integral) and 0 <= topic.multi_id <= 255):
            raise ValueError(f"topic {topic.name!r}: multi_id {topic.multi_id!r} not in [0, 255]")
        if (topic.name, topic.multi_id) in seen:
            raise ValueError(f"topic {topic.name!r} with multi_id {topic.multi_id} is given twice")
        seen.add((topic.name, topic.multi_id))
        t, r = _data_messages(topic, msg_id)
        stamps.append(t)
        records += r
        adds.append(_message("A", struct.pack("<BH", topic.multi_id, msg_id)
                             + topic.name.encode()))
    out += [_message("F", f"{name}:{''.join(f'{t} {f};' for t, f in fields)}".encode())
            for name, fields in formats.items()]
    for i, (stamp, level, text) in enumerate(messages):
        if not (isinstance(level, numbers.Integral) and 0 <= level <= 7
                and isinstance(text, str)):
            raise ValueError(f"logged message {i} ({stamp!r}, {level!r}, {text!r}): level must "
                             f"be an integer in [0, 7] and text a str")
        stamps.append(np.array([_uint64(stamp, f"logged message {i}: timestamp")], np.uint64))
        records.append(_message("L", struct.pack("<BQ", ord("0") + level, stamp) + text.encode()))
    order = np.argsort(np.concatenate(stamps), kind="stable")
    data = b"".join(out + adds + [records[i] for i in order])
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data)

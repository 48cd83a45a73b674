"""PX4 flight logs (ULog, read with pyulog) as
:class:`~drake_mlmpc.flightlogs.records.FlightRecord` s, and the simulator's flights written
as PX4 would log them.

Topics read (uORB message definitions of PX4's ``msg/``); each sample's time is its
``timestamp_sample`` where the message has one (when the sensor data was taken), else its
``timestamp``:

=============================  =============================================================
``vehicle_local_position``     x, y, z [m], vx, vy, vz [m/s]: NED, the estimator's origin
``vehicle_attitude``           q[0..3]: Hamilton (w, x, y, z), FRD body to NED
``vehicle_angular_velocity``   xyz[0..2]: body rates [rad/s], FRD (else
                               ``sensor_combined.gyro_rad``)
``vehicle_thrust_setpoint``    xyz[2]: normalised thrust along FRD z (negative up), instance 0
                               (older logs: ``actuator_controls_0.control[3]``, positive up)
``hover_thrust_estimate``      hover_thrust: the normalised thrust that hovers (else the
                               ``MPC_THR_HOVER`` parameter); f_u = thrust / hover * m g
``vehicle_land_detected``      landed, maybe_landed, ground_contact: airborne while all are
                               false (else
                               ``vehicle_status.arming_state`` armed and 0.2 m above the start)
=============================  =============================================================

The vehicle type is the ``MAV_TYPE`` parameter (else ``vehicle_status.system_type``): a log
of anything but a multicopter (:data:`MULTICOPTER_TYPES`) is refused.

The ground is the plane z = 0 of the local frame, at rest (a vehicle whose estimator started on
the ground). Two topics that no PX4 build logs carry what only a simulation knows and
are read when present: ``simulated_disturbance`` (xyz [N], NED: the true force, for
evaluation) and ``simulated_surface`` (position and velocity [NED] of the surface under the
vehicle).
"""

from __future__ import annotations

import contextlib
import io
import os
from typing import Dict, Optional

import numpy as np

from ..model.params import QuadrotorParams
from .frames import ned_from_world, normalized_from_thrust, thrust_from_normalized, world_from_ned
from .records import FlightLogError, FlightRecord, Signal

#: MAV_TYPE values of multicopters: quadrotor, coaxial, hexarotor, octorotor, tricopter,
#: dodecarotor, decarotor.
MULTICOPTER_TYPES = {2: "quadrotor", 3: "coaxial", 13: "hexarotor", 14: "octorotor",
                     15: "tricopter", 29: "dodecarotor", 35: "decarotor"}
#: Names of other MAV_TYPE values, for messages.
OTHER_TYPES = {0: "generic", 1: "fixed wing", 4: "helicopter", 10: "ground rover",
               11: "surface boat", 12: "submarine", 19: "VTOL tailsitter (duo)",
               20: "VTOL tailsitter (quad)", 21: "VTOL tiltrotor", 22: "VTOL fixed rotor",
               23: "VTOL tailsitter", 24: "VTOL tiltwing", 25: "VTOL reserved"}
#: vehicle_status.arming_state when armed.
ARMING_STATE_ARMED = 2
#: Height above the starting point that counts as airborne without a land detector [m].
AIRBORNE_HEIGHT = 0.2
TOPICS = ("vehicle_local_position", "vehicle_attitude", "vehicle_angular_velocity",
          "sensor_combined", "vehicle_thrust_setpoint", "actuator_controls_0",
          "hover_thrust_estimate", "vehicle_land_detected", "vehicle_status",
          "simulated_disturbance", "simulated_surface")


def truncation(path: str) -> Optional[str]:
    """Why the file ends inside a message (a log cut short), or None when every message
    ends where the next begins. pyulog reads such a file up to the cut without a word, so
    the message headers (uint16 size, uint8 type) are walked here from the 16-byte header
    on; a log with appended data (its flag bits' appended offsets, e.g. a crash dump) is
    walked piece by piece, and a message cut by the appended data is not a truncation (the
    logger's tail is overwritten there; pyulog reads to the offset, then from it)."""
    import struct
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 16:
        return f"{len(data)} bytes, shorter than the 16-byte ULog header"
    ends = [len(data)]
    if len(data) >= 16 + 3 + 40 and data[18] == ord("B"):
        incompat = data[19 + 8]
        offsets = struct.unpack_from("<3Q", data, 19 + 16)
        if incompat & 1:  # data appended at these offsets
            ends = sorted({o for o in offsets if 16 < o < len(data)}) + [len(data)]
    offset = 16
    for end_of_piece in ends:
        while offset + 3 <= end_of_piece:
            size, kind = struct.unpack_from("<HB", data, offset)
            end = offset + 3 + size
            if end > end_of_piece:
                break
            offset = end
        if end_of_piece != len(data):
            offset = end_of_piece
        elif offset != end_of_piece:
            size, kind = struct.unpack_from("<HB", data, offset) \
                if offset + 3 <= len(data) else (None, None)
            if size is None:
                return f"it ends inside a message header at byte {offset}"
            return (f"its message at byte {offset} "
                    f"({chr(kind) if 32 <= kind < 127 else kind!r}, {size} bytes) runs past "
                    f"the end of the file at byte {len(data)}")
    return None


def _open(path: str):
    """pyulog's ULog of ``path``, or a one-line :class:`FlightLogError`."""
    from pyulog import ULog
    if not os.path.isfile(path):
        raise FlightLogError(f"{path}: no such file")
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # pyulog print()s its warnings
            ulog = ULog(path, list(TOPICS), True)
    except Exception as err:  # pyulog raises many kinds on foreign or broken files
        text = str(err).strip().splitlines()
        raise FlightLogError(f"{path}: not a readable ULog file "
                             f"({type(err).__name__}: {text[0] if text else 'no detail'})") from err
    if getattr(ulog, "file_corruption", False):
        raise FlightLogError(f"{path}: the ULog file is corrupt (pyulog found bytes it could "
                             "not parse)")
    cut = truncation(path)
    if cut is not None:
        raise FlightLogError(f"{path}: the ULog file is truncated: {cut}")
    return ulog


def _topics(ulog) -> Dict[str, Dict[str, np.ndarray]]:
    """{topic: fields} of instance 0 of each topic (the lowest multi_id)."""
    out: Dict[str, Dict[str, np.ndarray]] = {}
    for d in sorted(ulog.data_list, key=lambda d: d.multi_id):
        out.setdefault(d.name, d.data)
    return out


def _time(fields: Dict[str, np.ndarray]) -> np.ndarray:
    """Sample times [s] of a topic: timestamp_sample where logged (and non-zero), else
    timestamp."""
    t = fields.get("timestamp_sample")
    if t is None or not np.all(t > 0):
        t = fields["timestamp"]
    return np.asarray(t, dtype=np.float64) * 1e-6


def _columns(fields, names, path, topic) -> np.ndarray:
    missing = [n for n in names if n not in fields]
    if missing:
        raise FlightLogError(f"{path}: topic {topic} has no field {missing[0]}")
    return np.column_stack([np.asarray(fields[n], dtype=float) for n in names])


def _ordered(t: np.ndarray, *values: np.ndarray):
    """Samples sorted by time, repeated times and non-finite values (an estimator not yet
    initialised logs NaN) dropped; a long stretch of them is then a gap."""
    order = np.argsort(t, kind="stable")
    t = t[order]
    values = tuple(np.asarray(v)[order] for v in values)
    keep = np.concatenate([[True], np.diff(t) > 0])
    for v in values:
        keep &= np.all(np.isfinite(v.reshape(len(v), -1)), axis=1)
    return (t[keep],) + tuple(v[keep] for v in values)


def vehicle_type(ulog, path: str) -> int:
    """The log's MAV_TYPE; refuses a log that is not of a multicopter."""
    mav_type = ulog.initial_parameters.get("MAV_TYPE")
    topics = _topics(ulog)
    if mav_type is None and "vehicle_status" in topics:
        mav_type = int(topics["vehicle_status"]["system_type"][0]) \
            if "system_type" in topics["vehicle_status"] else None
    if mav_type is None:
        raise FlightLogError(f"{path}: cannot tell the vehicle type (no MAV_TYPE parameter, no "
                             "vehicle_status topic)")
    mav_type = int(mav_type)
    if mav_type not in MULTICOPTER_TYPES:
        name = OTHER_TYPES.get(mav_type, "not a multicopter")
        raise FlightLogError(f"{path}: MAV_TYPE {mav_type} ({name}) is not a multicopter; "
                             "only multicopter logs can be read")
    return mav_type


def read_ulog(path: str, params: QuadrotorParams = QuadrotorParams(),
              hover_thrust: Optional[float] = None) -> FlightRecord:
    """One PX4 log as a flight in the library's frames; ``params.mass`` scales the thrust,
    by the log's hover-thrust estimate, or ``hover_thrust`` (normalised) when given (an old
    log's ``MPC_THR_HOVER`` is often not the vehicle's). Raises :class:`FlightLogError`
    (one line, naming the file) for a log that cannot be used."""
    path = os.fspath(path)
    ulog = _open(path)
    vehicle_type(ulog, path)
    topics = _topics(ulog)

    def need(name, alternative=None):
        if name in topics:
            return topics[name]
        if alternative is not None and alternative in topics:
            return None
        also = f" (nor {alternative})" if alternative else ""
        raise FlightLogError(f"{path}: the log has no {name} topic{also}")

    lp = need("vehicle_local_position")
    t_lp = _time(lp)
    pos_ned = _columns(lp, ("x", "y", "z"), path, "vehicle_local_position")
    vel_ned = _columns(lp, ("vx", "vy", "vz"), path, "vehicle_local_position")
    t_lp, pos_ned, vel_ned = _ordered(t_lp, pos_ned, vel_ned)
    att = need("vehicle_attitude")
    t_att, q = _ordered(_time(att), _columns(att, [f"q[{i}]" for i in range(4)], path,
                                             "vehicle_attitude"))
    av = need("vehicle_angular_velocity", "sensor_combined")
    if av is not None:
        t_w, rates = _ordered(_time(av), _columns(av, [f"xyz[{i}]" for i in range(3)], path,
                                                  "vehicle_angular_velocity"))
    else:
        sc = topics["sensor_combined"]
        t_w, rates = _ordered(_time(sc), _columns(sc, [f"gyro_rad[{i}]" for i in range(3)],
                                                  path, "sensor_combined"))
    t_thrust, thrust = _thrust(topics, ulog, path, params, hover_thrust)
    thrust_origin = ("vehicle_thrust_setpoint" if "vehicle_thrust_setpoint" in topics
                     else "actuator_controls_0")

    p, v, eta, omega = world_from_ned(pos_ned, vel_ned, q, rates)
    airborne = _airborne(topics, t_lp, p, path)
    extra = {}
    if "simulated_disturbance" in topics:
        d = topics["simulated_disturbance"]
        t_d, f = _ordered(_time(d), _columns(d, [f"xyz[{i}]" for i in range(3)], path,
                                             "simulated_disturbance"))
        extra["true_force"] = Signal(t_d, world_from_ned(f)[0])
    if "simulated_surface" in topics:
        s = topics["simulated_surface"]
        t_s, sp, sv = _ordered(_time(s), _columns(s, ("x", "y", "z"), path, "simulated_surface"),
                               _columns(s, ("vx", "vy", "vz"), path, "simulated_surface"))
        extra["surface"] = Signal(t_s, np.column_stack(world_from_ned(sp, sv)[:2]))
    origins = {"position": "vehicle_local_position", "velocity": "vehicle_local_position",
               "attitude": "vehicle_attitude",
               "rates": "vehicle_angular_velocity" if av is not None else "sensor_combined",
               "thrust": thrust_origin, "true_force": "simulated_disturbance",
               "surface": "simulated_surface"}
    return FlightRecord(path, Signal(t_lp, p), Signal(t_lp, v),
                        Signal(t_att, eta), Signal(t_w, omega), Signal(t_thrust, thrust),
                        airborne, **extra, origins=origins)


def _thrust(topics, ulog, path: str, params: QuadrotorParams,
            hover_thrust: Optional[float] = None):
    """(times, f_u [N]) from the thrust setpoint and the hover-thrust estimate (or the
    given ``hover_thrust``)."""
    if "vehicle_thrust_setpoint" in topics:
        ts = topics["vehicle_thrust_setpoint"]
        t, tz = _ordered(_time(ts), _columns(ts, ["xyz[2]"], path, "vehicle_thrust_setpoint"))
    elif "actuator_controls_0" in topics:
        ac = topics["actuator_controls_0"]
        t, tz = _ordered(_time(ac), -_columns(ac, ["control[3]"], path, "actuator_controls_0"))
    else:
        raise FlightLogError(f"{path}: the log has no vehicle_thrust_setpoint topic (nor "
                             "actuator_controls_0)")
    good = np.zeros(0, bool)
    if hover_thrust is not None:
        if not 0 < hover_thrust <= 1:
            raise ValueError(f"hover thrust must be in (0, 1], got {hover_thrust!r}")
    elif "hover_thrust_estimate" in topics:
        he = topics["hover_thrust_estimate"]
        # the estimate before it converged (e.g. on the ground) is not valid
        valid = np.asarray(he["valid"], dtype=bool) if "valid" in he else \
            np.ones(len(he["timestamp"]), bool)
        t_h, hover, valid = _ordered(_time(he), _columns(he, ["hover_thrust"], path,
                                                         "hover_thrust_estimate"), valid)
        good = valid & (hover[:, 0] > 0)
    if hover_thrust is not None:
        hover_at = np.full(len(t), float(hover_thrust))
    elif np.any(good):
        hover_at = np.interp(t, t_h[good], hover[good, 0])
    elif "MPC_THR_HOVER" in ulog.initial_parameters:
        hover_at = np.full(len(t), float(ulog.initial_parameters["MPC_THR_HOVER"]))
    else:
        raise FlightLogError(f"{path}: the log has no valid hover_thrust_estimate (nor an "
                             "MPC_THR_HOVER parameter) to scale the thrust to newtons")
    if not np.all(hover_at > 0):
        raise FlightLogError(f"{path}: hover thrust {float(np.min(hover_at))!r} is not positive")
    return t, thrust_from_normalized(tz[:, 0], hover_at, params.mass, params.gravity)


def _airborne(topics, t_lp: np.ndarray, p: np.ndarray, path: str) -> Signal:
    """1 while flying: the land detector's, else armed and above the start."""
    if "vehicle_land_detected" in topics:
        ld = topics["vehicle_land_detected"]
        t = _time(ld)
        landed = np.asarray(ld["landed"], dtype=bool)
        for stage in ("maybe_landed", "ground_contact"):  # the detector's earlier stages
            if stage in ld:
                landed = landed | np.asarray(ld[stage], dtype=bool)
        t, up = _ordered(t, (~landed).astype(float))
        return Signal(t, up)
    if "vehicle_status" in topics and "arming_state" in topics["vehicle_status"]:
        vs = topics["vehicle_status"]
        t_s, armed = _ordered(_time(vs), (np.asarray(vs["arming_state"]) ==
                                          ARMING_STATE_ARMED).astype(float))
        armed_at = np.interp(t_lp, t_s, armed) > 0.5
        high = p[:, 2] - p[0, 2] > AIRBORNE_HEIGHT
        return Signal(t_lp, (armed_at & high).astype(float))
    raise FlightLogError(f"{path}: the log has no vehicle_land_detected topic (nor "
                         "vehicle_status) to tell when the vehicle flies")


# -- the simulator's flights as PX4 logs them ---------------------------------------------

#: How each topic of a simulated log is sampled: its period on the simulator's log [s].
SIMULATED_PERIODS = {"vehicle_local_position": 0.02, "vehicle_attitude": 0.01,
                     "vehicle_angular_velocity": 0.01, "vehicle_thrust_setpoint": 0.01,
                     "hover_thrust_estimate": 0.1, "vehicle_land_detected": 0.5,
                     "vehicle_status": 1.0, "simulated_disturbance": 0.01,
                     "simulated_surface": 0.02}
#: The hover thrust the simulated vehicle's estimator reports (normalised).
SIMULATED_HOVER_THRUST = 0.45
#: Time on the ground before, between and after the simulated segments [s].
GROUND_TIME = 2.0
_XYZ = (("float", "x"), ("float", "y"), ("float", "z"))
_VXYZ = (("float", "vx"), ("float", "vy"), ("float", "vz"))
_STAMPS = (("uint64_t", "timestamp"), ("uint64_t", "timestamp_sample"))
FORMATS = {
    "vehicle_local_position": _STAMPS + (("bool", "xy_valid"), ("bool", "z_valid"),
                                         ("bool", "v_xy_valid"), ("bool", "v_z_valid"))
    + _XYZ + _VXYZ + (("float", "ax"), ("float", "ay"), ("float", "az"),
                      ("float", "heading")),
    "vehicle_attitude": _STAMPS + (("float[4]", "q"), ("float[4]", "delta_q_reset"),
                                   ("uint8_t", "quat_reset_counter")),
    "vehicle_angular_velocity": _STAMPS + (("float[3]", "xyz"), ("float[3]", "xyz_derivative")),
    "vehicle_thrust_setpoint": _STAMPS + (("float[3]", "xyz"),),
    "hover_thrust_estimate": _STAMPS + (("float", "hover_thrust"), ("float", "hover_thrust_var"),
                                        ("bool", "valid")),
    "vehicle_land_detected": (("uint64_t", "timestamp"), ("bool", "freefall"),
                              ("bool", "ground_contact"), ("bool", "maybe_landed"),
                              ("bool", "landed")),
    "vehicle_status": (("uint64_t", "timestamp"), ("uint8_t", "arming_state"),
                       ("uint8_t", "vehicle_type"), ("uint8_t", "system_type"),
                       ("bool", "is_vtol")),
    "simulated_disturbance": (("uint64_t", "timestamp"), ("float[3]", "xyz")),
    "simulated_surface": (("uint64_t", "timestamp"),) + _XYZ + _VXYZ,
}


def simulated_topics(segments, params: QuadrotorParams, noise: np.ndarray, lag: float,
                     rng: np.random.Generator, drop: float = 0.02,
                     mav_type: int = 2) -> list:
    """The ULog topics of simulated segments flown one after the other, with
    :data:`GROUND_TIME` on the ground before, between and after them.

    ``segments``: per segment the simulator's true signals on a uniform log (``time``,
    ``state`` (n, 12), ``input`` (n, 4), ``true_force`` (n, 3), ``surface`` (n, 6)) and
    ``noise`` draws (n, 12) of unit variance scaled by ``noise`` std (12,) per state
    component. The estimator's outputs (position, velocity, attitude) are the state
    ``lag`` seconds earlier plus the noise, the gyro the rates plus the noise; each
    topic keeps every k-th sample of its period (:data:`SIMULATED_PERIODS`) and drops a
    fraction ``drop`` of them at random, so that the topics' timestamps differ and are
    uneven, as in a real log.
    """
    from .ulog_format import Topic
    dt = float(segments[0]["time"][1] - segments[0]["time"][0])
    chunks, t0 = [], GROUND_TIME
    for seg in segments:
        t = seg["time"] - seg["time"][0]
        x = seg["state"]
        # the state lag seconds earlier; before the segment's start, extrapolated back along
        # its first step (the flight has no history there)
        rate = (x[1] - x[0]) / dt
        lagged = np.column_stack([np.interp(t - lag, t, x[:, j]) for j in range(12)])
        early = t < lag
        lagged[early] = x[0] + (t[early] - lag)[:, None] * rate
        measured = lagged + seg["noise"] * noise
        measured[:, 9:12] = x[:, 9:12] + seg["noise"][:, 9:12] * noise[9:12]
        # the land detector reports the flight once the estimator's outputs are the flight's
        chunks.append({"t": t0 + t, "measured": measured, "state": x,
                       "thrust": seg["input"][:, 0], "force": seg["true_force"],
                       "surface": seg["surface"], "air": t >= lag - 1e-9})
        t0 += t[-1] + dt + GROUND_TIME
    # the ground stretches: at rest and level on the ground (z = 0) below the neighbouring
    # segment's start (or, after the last, its end), motors idle
    n = int(round(GROUND_TIME / dt))

    def on_ground(t, state):
        x = np.zeros((n, 12))
        x[:, 0:2] = state[0:2]
        x[:, 8] = state[8]
        return {"t": t, "measured": x, "state": x, "thrust": np.zeros(n),
                "force": np.zeros((n, 3)), "surface": np.zeros((n, 6)), "air": np.zeros(n, bool)}

    ground = [on_ground(c["t"][0] - GROUND_TIME + dt * np.arange(n), c["state"][0])
              for c in chunks]
    ground.append(on_ground(chunks[-1]["t"][-1] + dt * (1 + np.arange(n)), chunks[-1]["state"][-1]))
    pieces = [p for pair in zip(ground, chunks) for p in pair] + [ground[-1]]
    log = {key: np.concatenate([p[key] for p in pieces]) for key in pieces[0]}
    stamp = np.round(log["t"] * 1e6).astype(np.uint64)

    def pick(topic):
        every = max(1, int(round(SIMULATED_PERIODS[topic] / dt)))
        idx = np.arange(int(rng.integers(every)), len(stamp), every)
        return idx[rng.random(len(idx)) >= drop]

    m = log["measured"]
    pos, vel, q, rates = ned_from_world(m[:, 0:3], m[:, 3:6], m[:, 6:9], m[:, 9:12])
    topics = []

    def add(name, idx, **fields):
        data = {"timestamp": stamp[idx]}
        if ("uint64_t", "timestamp_sample") in FORMATS[name]:
            data["timestamp_sample"] = stamp[idx]
        for key, value in fields.items():
            data[key] = np.asarray(value)[idx] if np.ndim(value) else np.full(len(idx), value)
        topics.append(Topic(name, FORMATS[name], data))

    i = pick("vehicle_local_position")
    acc = np.gradient(vel, log["t"], axis=0)
    add("vehicle_local_position", i, xy_valid=1, z_valid=1, v_xy_valid=1, v_z_valid=1,
        x=pos[:, 0], y=pos[:, 1], z=pos[:, 2], vx=vel[:, 0], vy=vel[:, 1], vz=vel[:, 2],
        ax=acc[:, 0], ay=acc[:, 1], az=acc[:, 2],
        heading=np.arctan2(2 * (q[:, 0] * q[:, 3] + q[:, 1] * q[:, 2]),
                           1 - 2 * (q[:, 2] ** 2 + q[:, 3] ** 2)))
    i = pick("vehicle_attitude")
    add("vehicle_attitude", i, q=q, delta_q_reset=np.zeros((len(stamp), 4)), quat_reset_counter=0)
    i = pick("vehicle_angular_velocity")
    add("vehicle_angular_velocity", i, xyz=rates, xyz_derivative=np.zeros((len(stamp), 3)))
    thrust = np.zeros((len(stamp), 3))
    thrust[:, 2] = normalized_from_thrust(log["thrust"], SIMULATED_HOVER_THRUST, params.mass,
                                          params.gravity)
    add("vehicle_thrust_setpoint", pick("vehicle_thrust_setpoint"), xyz=thrust)
    add("hover_thrust_estimate", pick("hover_thrust_estimate"),
        hover_thrust=SIMULATED_HOVER_THRUST, hover_thrust_var=1e-4, valid=1)
    # the land detector: every period and at each change
    changes = np.flatnonzero(np.diff(log["air"].astype(int))) + 1
    i = np.union1d(pick("vehicle_land_detected"), np.concatenate([[0], changes]))
    landed = ~log["air"]
    add("vehicle_land_detected", i, freefall=0, ground_contact=0, maybe_landed=landed,
        landed=landed)
    add("vehicle_status", np.union1d(pick("vehicle_status"), [0]), arming_state=ARMING_STATE_ARMED,
        vehicle_type=1, system_type=mav_type, is_vtol=0)
    force = ned_from_world(log["force"])[0]
    add("simulated_disturbance", pick("simulated_disturbance"), xyz=force)
    s_pos, s_vel = ned_from_world(log["surface"][:, 0:3], log["surface"][:, 3:6])[:2]
    add("simulated_surface", pick("simulated_surface"), x=s_pos[:, 0], y=s_pos[:, 1],
        z=s_pos[:, 2], vx=s_vel[:, 0], vy=s_vel[:, 1], vz=s_vel[:, 2])
    return topics


def write_simulated_ulog(path: str, topics: list, mav_type: int = 2,
                         info: Optional[dict] = None) -> None:
    """Writes simulated topics as a ULog with PX4's identifying info and parameters."""
    from .ulog_format import write_ulog
    write_ulog(path, topics, parameters={"MAV_TYPE": int(mav_type),
                                         "MPC_THR_HOVER": SIMULATED_HOVER_THRUST},
               info={"sys_name": "drake-mlmpc simulation", "ver_hw": "SITL",
                     **(info or {})})

"""Tests of thrust_estimator.bag.codec: the fast CDR layouts byte for byte against rosbags, and decoding."""

from __future__ import annotations

import math
import struct
from typing import Any

import numpy as np
import pytest
from bag_samples import TS, T, header, vec
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator import bag as bagpkg
from thrust_estimator.bag import (
    DiagnosticEntry,
    pack_twist_stamped,
    pack_wrench_stamped,
    parse_joint_state,
    parse_vector_stamped,
)
from thrust_estimator.bag.codec import joint_values, parse_joint_states
from thrust_estimator.bag.errors import JointNotInMessageError, MalformedMessageError
from thrust_estimator.core.errors import InputError

# ----------------------------------------------------------------------------- fast CDR


@pytest.mark.parametrize("frame_id", ["", "b", "base_link", "propeller"])
@pytest.mark.parametrize("stamp_ns", [0, 5_000_000, 1_234_567_890_123])
def test_fast_cdr_equals_rosbags(frame_id: str, stamp_ns: int) -> None:
    rng = np.random.default_rng(7)
    v, e = rng.normal(size=2) * 100
    js = T[bagpkg.JOINT_STATE](
        header=header(stamp_ns, frame_id),
        name=["propeller_shaft"],
        position=np.array([], dtype=np.float64),
        velocity=np.array([v]),
        effort=np.array([e]),
    )
    assert bagpkg.serialize_joint_state(stamp_ns, v, e, frame_id=frame_id) == bytes(
        TS.serialize_cdr(js, bagpkg.JOINT_STATE)
    )
    f, q = rng.normal(size=(2, 3))
    wr = T[bagpkg.WRENCH_STAMPED](
        header=header(stamp_ns, frame_id),
        wrench=T["geometry_msgs/msg/Wrench"](force=vec(*f), torque=vec(*q)),
    )
    assert bagpkg.serialize_vector_stamped(stamp_ns, f, q, frame_id=frame_id) == bytes(
        TS.serialize_cdr(wr, bagpkg.WRENCH_STAMPED)
    )
    tw = T[bagpkg.TWIST_STAMPED](
        header=header(stamp_ns, frame_id),
        twist=T["geometry_msgs/msg/Twist"](linear=vec(*f), angular=vec(*q)),
    )
    assert bagpkg.serialize_vector_stamped(stamp_ns, f, q, frame_id=frame_id) == bytes(
        TS.serialize_cdr(tw, bagpkg.TWIST_STAMPED)
    )
    assert bagpkg.serialize_float64(v) == bytes(TS.serialize_cdr(T[bagpkg.FLOAT64](data=v), bagpkg.FLOAT64))
    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    clk = T[bagpkg.CLOCK](clock=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec))
    assert bagpkg.serialize_clock(stamp_ns) == bytes(TS.serialize_cdr(clk, bagpkg.CLOCK))


@pytest.mark.parametrize("frame_id", ["", "base_link"])
def test_fast_diagnostics_cdr_equals_rosbags(frame_id: str) -> None:
    entries = [
        DiagnosticEntry("plant_simulator: plant", "running", 0, "sim", {"omega": "1.5", "quadrant": "1"}),
        DiagnosticEntry("x", "", 2, "", {}),
        DiagnosticEntry("ünïcode", "warn ü", 1, "h", {"kéy": "välue", "": ""}),
    ]
    t = T
    msg = t[bagpkg.DIAGNOSTIC_ARRAY](
        header=header(1_500_000_001, frame_id),
        status=[
            t["diagnostic_msgs/msg/DiagnosticStatus"](
                level=e.level,
                name=e.name,
                message=e.message,
                hardware_id=e.hardware_id,
                values=[t["diagnostic_msgs/msg/KeyValue"](key=k, value=v) for k, v in e.values.items()],
            )
            for e in entries
        ],
    )
    expected = bytes(TS.serialize_cdr(msg, bagpkg.DIAGNOSTIC_ARRAY))
    assert bagpkg.serialize_diagnostics(1_500_000_001, entries, frame_id=frame_id) == expected
    empty = t[bagpkg.DIAGNOSTIC_ARRAY](header=header(0, frame_id), status=[])
    assert bagpkg.serialize_diagnostics(0, [], frame_id=frame_id) == bytes(
        TS.serialize_cdr(empty, bagpkg.DIAGNOSTIC_ARRAY)
    )


def test_diagnostic_level_checked() -> None:
    with pytest.raises(InputError, match="diagnostic level = 7"):
        DiagnosticEntry("x", level=7)


def test_joint_state_other_joint_name_matches_rosbags() -> None:
    js = T[bagpkg.JOINT_STATE](
        header=header(3),
        name=["abc"],
        position=np.array([], dtype=np.float64),
        velocity=np.array([1.0]),
        effort=np.array([2.0]),
    )
    assert bagpkg.serialize_joint_state(3, 1.0, 2.0, name="abc") == bytes(
        TS.serialize_cdr(js, bagpkg.JOINT_STATE)
    )


# ----------------------------------------------------------------------------- decoding

JointState = T["sensor_msgs/msg/JointState"]
Header = T["std_msgs/msg/Header"]
Time = T["builtin_interfaces/msg/Time"]


def _joint_state(names: list[str], vel: list[float], eff: list[float], frame: str = "", pos: Any = ()) -> Any:
    return JointState(
        header=Header(stamp=Time(sec=12, nanosec=345), frame_id=frame),
        name=names,
        position=np.array(pos, dtype=np.float64),
        velocity=np.array(vel, dtype=np.float64),
        effort=np.array(eff, dtype=np.float64),
    )


@pytest.mark.parametrize("little_endian", [True, False])
@pytest.mark.parametrize(
    ("names", "pos", "vel", "eff", "frame", "expected"),
    [
        ([], [], [1.5], [2.5], "", (1.5, 2.5)),
        (["a", "propeller_shaft"], [1.0, 2.0], [3.0, 4.0], [5.0, 6.0], "abc", (4.0, 6.0)),
        (["propeller_shaft"], [], [7.0], [8.0], "frame_xyz_1", (7.0, 8.0)),
        ([], [1.0, 2.0, 3.0], [9.0], [10.0, 11.0], "x" * 7, (9.0, 10.0)),
    ],
)
def test_parse_joint_state_matches_rosbags(
    little_endian: bool,
    names: list[str],
    pos: list[float],
    vel: list[float],
    eff: list[float],
    frame: str,
    expected: tuple[float, float],
) -> None:
    raw = bytes(
        TS.serialize_cdr(
            _joint_state(names, vel, eff, frame, pos), JointState.__msgtype__, little_endian=little_endian
        )
    )
    assert parse_joint_state(raw) == (12_000_000_345, *expected)


@pytest.mark.parametrize(
    ("msg", "reason"),
    [
        (_joint_state(["other"], [1.0], [2.0]), "not in name"),
        (_joint_state([], [], [2.0]), "no velocity"),
        (_joint_state([], [1.0], []), "no effort"),
    ],
)
def test_parse_joint_state_refuses_malformed(msg: Any, reason: str) -> None:
    raw = bytes(TS.serialize_cdr(msg, JointState.__msgtype__))
    with pytest.raises(ValueError, match=reason):
        parse_joint_state(raw)
    with pytest.raises((ValueError, struct.error)):
        parse_joint_state(raw[:20])


_NAMES = st.lists(st.sampled_from(["propeller_shaft", "port", "stbd"]), max_size=3)
_VALUES = st.lists(
    st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([math.nan, math.inf])),
    max_size=3,
)


def _same(a: object, b: object) -> bool:
    """Equal, NaN equal to NaN."""
    if isinstance(a, tuple) and isinstance(b, tuple):
        pairs = zip(a, b, strict=True)
        return len(a) == len(b) and all(x == y or (math.isnan(x) and math.isnan(y)) for x, y in pairs)
    return a == b


@given(names=_NAMES, vel=_VALUES, eff=_VALUES, little_endian=st.booleans())
def test_the_cdr_readers_follow_the_plain_joint_state_rule(
    names: list[str], vel: list[float], eff: list[float], little_endian: bool
) -> None:
    """parse_joint_state and parse_joint_states give what joint_values gives on the same message."""
    raw = bytes(
        TS.serialize_cdr(_joint_state(names, vel, eff), JointState.__msgtype__, little_endian=little_endian)
    )
    joints = ["propeller_shaft", "stbd"]
    stamp, many = parse_joint_states(raw, [j.encode() for j in joints])
    assert stamp == 12_000_000_345
    for joint, got in zip(joints, many, strict=True):
        want = joint_values(names, vel, eff, joint)
        # of several joints, a message without names is no joint's (index 0 would be every joint's)
        assert _same(got, want if names else None), (joint, got, want)
        if want is None:
            with pytest.raises(JointNotInMessageError):
                parse_joint_state(raw, joint)
        elif isinstance(want, str):
            with pytest.raises(MalformedMessageError, match=want):
                parse_joint_state(raw, joint)
        else:
            assert _same(parse_joint_state(raw, joint)[1:], want)


def test_joint_values_rule() -> None:
    nan = math.nan
    assert joint_values([], [1.0], [2.0], "x") == (1.0, 2.0)  # no names: index 0
    assert joint_values(["a", "x", "x"], [1.0, 2.0, 3.0], [4.0, 5.0, 6.0], "x") == (2.0, 5.0)  # the first
    assert joint_values(["a"], [1.0], [2.0], "x") is None  # another driver's
    assert joint_values(["x"], [], [2.0], "x") == "no velocity for the joint"
    assert joint_values(["x"], [1.0], [], "x") == "no effort for the joint"
    assert _same(joint_values(["x"], [nan], [2.0], "x"), (nan, 2.0))  # passed on: the consumer refuses it


@pytest.mark.parametrize("frame", ["", "a", "abcd", "abcdefgh"])
def test_pack_matches_rosbags(frame: str) -> None:
    raw = pack_wrench_stamped(12_000_000_345, 1.25, -3.5, frame_id=frame)
    msg = TS.deserialize_cdr(raw, "geometry_msgs/msg/WrenchStamped")
    assert (msg.header.frame_id, msg.wrench.force.x, msg.wrench.torque.x) == (frame, 1.25, -3.5)
    assert bytes(TS.serialize_cdr(msg, "geometry_msgs/msg/WrenchStamped")) == raw
    assert parse_vector_stamped(raw) == (12_000_000_345, (1.25, 0.0, 0.0, -3.5, 0.0, 0.0))
    tw = TS.deserialize_cdr(pack_twist_stamped(5, 0.75, frame_id=frame), "geometry_msgs/msg/TwistStamped")
    assert (tw.header.stamp.nanosec, tw.twist.linear.x) == (5, 0.75)


# ----------------------------------------------------------------------------- JointState fast path


def _random_joint_state(draw: Any, layouts: list[tuple[Any, ...]]) -> bytes:
    """A JointState through rosbags' serialiser: a layout seen before (new stamp and values) or a new one."""
    from hypothesis import strategies as st

    from thrust_estimator.bag.metadata import typestore

    store = typestore()
    types = store.types
    if layouts and draw(st.booleans()):
        frame, names, n_pos, n_vel, n_eff, little = draw(st.sampled_from(layouts))
    else:
        frame = draw(st.sampled_from(["", "base", "drive_7"]))
        pool = ["propeller_shaft", "port", "stbd", "x"]
        names = draw(st.lists(st.sampled_from(pool), max_size=3, unique=True))
        n_pos, n_vel, n_eff = (draw(st.integers(0, 4)) for _ in range(3))
        little = draw(st.booleans())
        layouts.append((frame, names, n_pos, n_vel, n_eff, little))
    value = st.floats(allow_nan=False, width=64)
    stamp = types["builtin_interfaces/msg/Time"](
        sec=draw(st.integers(0, 2**31 - 1)), nanosec=draw(st.integers(0, 999_999_999))
    )
    msg = types[bagpkg.JOINT_STATE](
        header=types["std_msgs/msg/Header"](stamp=stamp, frame_id=frame),
        name=names,
        position=np.array([draw(value) for _ in range(n_pos)], dtype=np.float64),
        velocity=np.array([draw(value) for _ in range(n_vel)], dtype=np.float64),
        effort=np.array([draw(value) for _ in range(n_eff)], dtype=np.float64),
    )
    return bytes(store.serialize_cdr(msg, bagpkg.JOINT_STATE, little_endian=little))


def _outcome(parse: Any, raw: bytes, joint: str) -> Any:
    try:
        return parse(raw, joint)
    except InputError as err:
        return f"{type(err).__name__}: {err}"


def test_joint_state_fast_path_matches_the_scanner() -> None:
    """A run of random messages, most laid out like an earlier one: parse_joint_state as the scanner."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from thrust_estimator.bag.codec import parse_joint_state_scan

    @settings(max_examples=200, deadline=None, derandomize=True)
    @given(st.data())
    def check(data: st.DataObject) -> None:
        layouts: list[tuple[Any, ...]] = []
        for _ in range(20):
            raw = _random_joint_state(data.draw, layouts)
            joint = data.draw(st.sampled_from(["propeller_shaft", "port"]))
            assert _outcome(parse_joint_state, raw, joint) == _outcome(parse_joint_state_scan, raw, joint)

    check()

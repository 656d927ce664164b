"""Tests of thrust_estimator.nodes.messages, and a message through the harness in a private Context."""

from __future__ import annotations

import math

import pytest
from harness import RosHarness
from hypothesis import given
from hypothesis import strategies as st
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from thrust_estimator.bag.codec import NO_VELOCITY, joint_index, joint_values
from thrust_estimator.nodes.messages import joint_state, joint_velocity, twist_stamped, wrench_stamped
from thrust_estimator.nodes.stamps import ns_to_stamp, stamp_to_ns

pytestmark = pytest.mark.ros


def test_message_builders_and_joint_lookup() -> None:
    stamp = ns_to_stamp(7)
    js = joint_state(stamp, "propeller_shaft", 3.5, -0.25)
    assert (list(js.name), list(js.velocity), list(js.effort)) == (["propeller_shaft"], [3.5], [-0.25])
    assert joint_velocity(js, "propeller_shaft") == 3.5
    assert joint_velocity(js, "other") is None
    assert joint_velocity(JointState(velocity=[2.0]), "propeller_shaft") == 2.0  # no names: index 0
    assert joint_velocity(JointState(name=["propeller_shaft"], velocity=[float("nan")]), "x") is None
    assert twist_stamped(stamp, 0.5).twist.linear.x == 0.5
    wr = wrench_stamped(stamp, 10.0, 1.5)
    assert (wr.wrench.force.x, wr.wrench.torque.x, stamp_to_ns(wr.header.stamp)) == (10.0, 1.5, 7)


def test_harness_delivers_messages() -> None:
    with RosHarness() as ros:
        got = ros.collect("chatter", Float64)
        pub = ros.publisher("chatter", Float64)
        assert ros.wait_for_subscribers(pub)

        def send_and_check() -> bool:
            pub.publish(Float64(data=1.5))
            return bool(got)

        assert ros.spin_until(send_and_check, timeout=10.0)
        assert got[0].data == 1.5


@given(
    names=st.lists(st.sampled_from(["propeller_shaft", "port"]), max_size=3),
    vel=st.lists(st.sampled_from([1.5, -2.0, math.nan, math.inf]), max_size=3),
    eff=st.lists(st.sampled_from([0.5, math.nan]), max_size=3),
)
def test_joint_velocity_follows_the_rule(names: list[str], vel: list[float], eff: list[float]) -> None:
    """The controller's reader and the estimator's (the CDR codec) take a sample by one rule."""
    got = joint_velocity(JointState(name=names, velocity=vel, effort=eff), "propeller_shaft")
    want = joint_values(names, vel, eff, "propeller_shaft")
    if want is None or want == NO_VELOCITY:
        assert got is None
    else:
        expected = vel[joint_index(names, "propeller_shaft") or 0]
        assert got is not None
        assert got == expected or (math.isnan(got) and math.isnan(expected))  # non-finite passed on

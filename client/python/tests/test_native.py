"""The native ports without a service: validation before sending, port
errors, the clock, the path / law / plan types."""

from __future__ import annotations

import time

import numpy as np
import pytest

import ssm_client as ssm

GOOD = [0.5, 0.0, 0.2, 0.5, 0.0, 1.6, 0.3]


def test_monotonic_ns_is_the_clock_of_time_monotonic_ns():
    a = time.monotonic_ns()
    sut = ssm.monotonic_ns()
    b = time.monotonic_ns()
    assert a <= sut <= b


def test_a_valid_sample_is_sent_and_counted(prefix):
    sut = ssm.Tracker(prefix)
    now = ssm.monotonic_ns()
    assert sut.publish(np.array([GOOD]), now) == 1
    assert sut.publish(np.zeros((0, 7)), now) == 2  # nobody seen
    assert sut.publish(np.tile(GOOD, (16, 1)), now + 1) == 3
    edge = [100.0, -100.0, 0.0, 0.0, 0.0, 0.0, 2.0]
    assert sut.publish([edge], now + 2) == 4
    assert sut.seq == 4


BAD = {
    "17 capsules": (np.tile(GOOD, (17, 1)), "17 capsules; at most 16"),
    "nan": ([GOOD[:3] + [np.nan] + GOOD[4:]], "not finite"),
    "inf radius": ([GOOD[:6] + [np.inf]], "not finite"),
    "negative radius": ([GOOD[:6] + [-0.01]], "radius -0.01 m is outside"),
    "radius above 2 m": ([GOOD[:6] + [2.01]], "radius 2.01 m is outside"),
    "coordinate beyond 100 m": ([[100.5] + GOOD[1:]], r"beyond ±100"),
    "6 columns": ([GOOD[:6]], r"\(n, 7\)"),
    "3-d array": (np.zeros((1, 2, 7)), r"\(n, 7\)"),
}


@pytest.mark.parametrize("capsules,message", BAD.values(), ids=BAD.keys())
def test_a_bad_sample_raises_value_error_and_is_not_sent(prefix, capsules, message):
    sut = ssm.Tracker(prefix)
    with pytest.raises(ValueError, match=message):
        sut.publish(capsules, ssm.monotonic_ns())
    assert sut.seq == 0


def test_stamps_must_be_set_and_never_go_back(prefix):
    sut = ssm.Tracker(prefix)
    with pytest.raises(ValueError, match="stamp_ns 0 is out of range"):
        sut.publish([GOOD], 0)
    now = ssm.monotonic_ns()
    sut.publish([GOOD], now)
    with pytest.raises(ValueError, match="older than the previous"):
        sut.publish([GOOD], now - 1)
    assert sut.seq == 1
    assert sut.publish([GOOD], now) == 2  # the same stamp again is in order


# The bad-input table of client/python/README.md ("Bad input"), row by row:
# (capsules, stamp) -> exception and message. Nothing is sent, and the
# next good sample is judged against the last one sent.
BAD_INPUT = {
    "stamp ahead (time.time_ns())": ([GOOD], lambda now: time.time_ns(), ValueError, r"ahead of CLOCK_MONOTONIC"),
    "stamp 3 s ahead": ([GOOD], lambda now: now + 3_000_000_000, ValueError, r"3\.0\d\d s ahead"),
    "stamp 5 ms ahead": ([GOOD], lambda now: now + 5_000_000, ValueError, r"at most 1 ms"),
    "negative stamp": ([GOOD], lambda now: -1, ValueError, r"stamp_ns -1 is out of range"),
    "stamp 2**64": ([GOOD], lambda now: 2**64, ValueError, r"stamp_ns 18446744073709551616 is out of range"),
    "float stamp": ([GOOD], lambda now: float(now), TypeError, r"stamp_ns must be an int.*not float"),
    "bool stamp": ([GOOD], lambda now: True, TypeError, r"stamp_ns must be an int.*not bool"),
    "dict as capsules": ({"a": 1}, lambda now: now, TypeError, r"capsules must be array-like.*not dict"),
    "complex value": ([GOOD[:2] + [0.2 + 1j] + GOOD[3:]], lambda now: now, TypeError, r"capsules\[0\]\[2\] is a complex"),
    "True as radius": ([GOOD[:6] + [True]], lambda now: now, TypeError, r"capsules\[0\]\[6\] is a bool"),
}


@pytest.mark.parametrize("capsules,stamp,error,message", BAD_INPUT.values(), ids=BAD_INPUT.keys())
def test_bad_input_names_the_argument_and_changes_nothing(prefix, capsules, stamp, error, message):
    sut = ssm.Tracker(prefix)
    now = ssm.monotonic_ns()
    assert sut.publish([GOOD], now) == 1
    with pytest.raises(error, match=message):
        sut.publish(capsules, stamp(now))
    assert sut.seq == 1
    # A refused sample changes nothing: the next good stamp is accepted.
    assert sut.publish([GOOD], ssm.monotonic_ns()) == 2


def test_a_second_tracker_on_a_prefix_is_a_port_error(prefix):
    first = ssm.Tracker(prefix)
    with pytest.raises(ssm.PortError, match=f"publisher on `{prefix}/ssm/human`"):
        ssm.Tracker(prefix)
    del first
    ssm.Tracker(prefix)  # the slot is free again


def test_port_error_is_a_runtime_error():
    assert issubclass(ssm.PortError, RuntimeError)


def test_a_reader_without_service_has_no_command(prefix):
    assert ssm.CommandReader(prefix).latest() is None


def test_a_bad_service_name_is_a_port_error():
    with pytest.raises(ssm.PortError, match="service name"):
        ssm.Tracker("iox2://reserved")


def test_path_law_and_plan_evaluate_as_the_contract_says():
    path = ssm.JointPath.rest_to_rest([[0.0] * 7, [0.5] * 7])
    assert (path.dof, path.n_segments) == (7, 1)
    q, dq = path.eval(0.5)
    assert q == pytest.approx([0.25] * 7) and len(dq) == 7
    law = ssm.TimingLaw.to_rest(10.0, 11.8, 12.2)
    assert (law.start, law.end) == (10.0, 12.2)
    assert law.eval(9.0) == (0.0, 0.0, 0.0)
    g, gd, _ = law.eval(11.0)
    assert 0 < g < 1 and gd > 0
    assert law.eval(13.0)[0] == pytest.approx(1.0)
    plan = ssm.StopPlan(11.0, g, gd, 0.0, 0.2)
    end = plan.eval(11.2)
    assert end[1] == 0.0 and end[0] == pytest.approx(g + plan.distance())
    assert plan.kind == "quintic" and plan.phase == [0.0, 0.0, 0.0]
    own = ssm.own_stop_plan(law, 11.0, 0.5)
    assert own.t_star == 11.0 and 0 < own.t_s <= 0.5 and own.kind == "quintic"
    # The brake of the contract's worked example (§7): D = 8, J = 800.
    brake = ssm.StopPlan.brake(102.76, 0.552, 0.2, 0.0, 8.0, 800.0)
    assert brake.kind == "brake"
    assert brake.phase == pytest.approx([0.01, 0.015, 0.01])
    assert brake.jerk == pytest.approx([-800.0, 0.0, 800.0])
    assert brake.t_s == pytest.approx(0.035)
    g, gd, gdd = brake.eval(102.7775)
    assert (g, gd, gdd) == (pytest.approx(0.5548416667), pytest.approx(0.1), pytest.approx(-8.0))
    assert brake.eval(102.795) == (pytest.approx(0.5555), 0.0, 0.0)
    with pytest.raises(ValueError):
        ssm.StopPlan.brake(102.76, 0.552, 0.2, 0.0, -1.0, 800.0)
    assert ssm.restart_law(20.0, 0.3, 0.1, 0.5, 0.1).eval(19.0)[0] == pytest.approx(0.3)
    assert ssm.TimingLaw.hold(5.0, 0.4).eval(7.0) == (pytest.approx(0.4), 0.0, 0.0)


@pytest.mark.parametrize(
    "build",
    [
        lambda: ssm.JointPath.rest_to_rest([[0.0] * 9, [1.0] * 9]),
        lambda: ssm.JointPath.rest_to_rest([[0.0] * 7]),
        lambda: ssm.TimingLaw.to_rest(2.0, 1.0, 3.0),
        lambda: ssm.TimingLaw([0.0, 1.0], [[0.0, 1.0, 0, 0, 0, 0]]),  # not at rest at its end
    ],
    ids=["9 joints", "one waypoint", "breaks back", "moving at end"],
)
def test_an_invalid_path_or_law_is_a_value_error(build):
    with pytest.raises(ValueError):
        build()


def test_robot_state_publisher_validates_before_sending(prefix):
    sut = ssm.RobotStatePublisher(prefix)
    z7 = [0.0] * 7
    with pytest.raises(ValueError, match="between 1 and 8"):
        sut.publish("following", 1, [0.0] * 9, [0.0] * 9, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="the same count"):
        sut.publish("following", 1, z7, [0.0] * 6, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="not finite"):
        sut.publish(0, 1, z7, z7, float("nan"), 0.0, 0.0)
    with pytest.raises(ValueError, match="mode"):
        sut.publish("running", 1, z7, z7, 0.0, 0.0, 0.0)
    assert sut.seq == 0
    assert sut.publish("stopped", 1, z7, z7, 0.0, 0.0, 0.0) == 1
    path = ssm.JointPath.rest_to_rest([z7, [0.5] * 7])
    assert sut.publish_on_path(0, 1, path, 0.5, 0.1, 0.0) == 2
    ssm.PathPublisher(prefix).publish(1, path, ssm.TimingLaw.hold(1.0, 0.0))

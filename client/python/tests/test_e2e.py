"""End to end against `ssm serve` over real shared memory: this process is
the tracker (and reads the commands), `ssm mock-controller` the robot.

Checked: every command reports the human sample it read (`human_seq` is a
seq this tracker published); without a robot the service stops with
`stale_input`; with the mock robot running and the person 4 m away it lets
the robot continue; with the person at the robot it stops it for `danger`.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time

import numpy as np
import pytest

import ssm_client as ssm
from conftest import REPO, person, unique_prefix
from ssm_client import skeleton

CONFIG = REPO / "config" / "service.toml"


class Proc:
    """An `ssm` child process, stderr to a log, ended in teardown."""

    def __init__(self, ssm_bin, args, log_path):
        self.log_path = log_path
        self.log = open(log_path, "wb")
        self.p = subprocess.Popen(
            [str(ssm_bin), *args], cwd=REPO, stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=self.log,
        )  # fmt: skip

    def text(self) -> str:
        self.log.flush()
        return self.log_path.read_text(errors="replace")

    def stop(self) -> int:
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGTERM)
            try:
                self.p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
        self.log.close()
        return self.p.returncode


@pytest.fixture
def procs():
    started = []
    yield started
    for p in reversed(started):
        p.stop()


def run_for(seconds, tracker, capsules, reader, until):
    """Publish `capsules` every 10 ms (stamped now) and read commands until
    `until(cmd, published_seqs)` holds (returns that command) or `seconds`
    pass (None). Every command's human_seq must be 0 or a published seq."""
    published = set()
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        published.add(tracker.publish(capsules, ssm.monotonic_ns()))
        cmd = reader.latest()
        if cmd is not None:
            assert cmd.version == ssm.CONTRACT_VERSION
            assert cmd.human_seq == 0 or cmd.human_seq <= max(published), cmd
            if until(cmd, published):
                return cmd
        time.sleep(0.01)
    return None


def test_serve_answers_the_python_tracker_and_stops_for_a_near_person(ssm_bin, procs, tmp_path):
    prefix = unique_prefix("pye2e")
    serve = Proc(ssm_bin, ["serve", "--config", str(CONFIG), "--prefix", prefix], tmp_path / "serve.log")
    procs.append(serve)
    tracker = ssm.Tracker(prefix)
    reader = ssm.CommandReader(prefix)
    far = skeleton.persons_to_capsules([person(at=(4.0, 0.0))])
    near = skeleton.persons_to_capsules([person(at=(0.45, 0.0))])

    # (a) No robot: each command reads our sample, and stops for stale input.
    cmd = run_for(20, tracker, far, reader, lambda c, pub: c.human_seq in pub)
    assert cmd is not None, f"no command read our samples:\n{serve.text()}"
    assert (cmd.action, cmd.reason, cmd.plan_valid) == ("stop", "stale_input", False), cmd
    assert cmd.is_stop and cmd.state_seq == 0
    d = cmd.as_dict()
    assert d["human_seq"] == cmd.human_seq and set(d["plan"]) == {"kind", "t_star", "gamma", "gamma_dot", "gamma_ddot", "t_s", "phase", "jerk"}

    # (b) The mock robot runs; the person 4 m away: the robot may continue.
    ctrl = Proc(
        ssm_bin,
        ["mock-controller", "--config", str(CONFIG), "--prefix", prefix, "--repeat", "--seconds", "120"],
        tmp_path / "controller.log",
    )
    procs.append(ctrl)
    cmd = run_for(
        30, tracker, far, reader,
        lambda c, pub: c.human_seq in pub and c.action == "continue" and c.state_seq > 0
        and c.plan_valid and c.reason == "clear",
    )  # fmt: skip
    assert cmd is not None, f"no clear continue:\n{serve.text()}\n{ctrl.text()}"
    assert len(cmd.radii) == cmd.num_radii > 0 and cmd.min_clearance > 0.0, cmd

    # (c) The person at the robot: a danger stop answering our sample.
    first_near = tracker.seq + 1
    cmd = run_for(
        30, tracker, near, reader,
        lambda c, pub: c.human_seq >= first_near and c.reason == "danger",
    )  # fmt: skip
    assert cmd is not None, f"no danger stop:\n{serve.text()}\n{ctrl.text()}"
    assert cmd.action == "stop" and cmd.min_clearance < 0.0, cmd
    assert ctrl.p.poll() is None and serve.p.poll() is None
    assert serve.stop() == 0, serve.text()

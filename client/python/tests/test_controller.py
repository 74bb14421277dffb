"""The Python `Controller` (the C library's driver): its checks, and the
reference task run from Python at 1 kHz against `ssm serve` and the mock
tracker: it finishes the task, executes the stops the service commands,
and every state it sent was valid to the service."""

from __future__ import annotations

import json
import math
import time

import pytest

import ssm_client as ssm
from conftest import unique_prefix
from test_e2e import CONFIG, Proc, procs  # noqa: F401 (the fixture)

WAYPOINTS = [[0.0] * 7, [0.1] * 7, [0.2] * 7]


def test_the_controller_refuses_bad_tasks_and_waits_at_the_start(prefix):
    ctl = ssm.Controller(prefix)
    with pytest.raises(ValueError, match="no task"):
        ctl.tick()
    with pytest.raises(ValueError, match="same number of joints"):
        ctl.set_task([[0.0] * 7, [0.1] * 6], 2.0)
    with pytest.raises(ValueError):
        ctl.set_task([[0.0] * 7], 2.0)  # one waypoint: no leg
    with pytest.raises(ValueError):
        ctl.set_task([[0.0] * 7, [math.nan] * 7], 2.0)
    with pytest.raises(ValueError):
        ctl.set_task(WAYPOINTS, 0.0)
    with pytest.raises(ValueError):
        ssm.Controller(prefix + "_b", restart_ramp=-1.0)
    ctl.set_task(WAYPOINTS, 2.0)
    sp = ctl.tick()
    # No service answers: it stands at the start of the path, on path id 0.
    assert sp["phase"] == "waiting" and sp["path_id"] == 0 and sp["dof"] == 7
    assert sp["q"] == WAYPOINTS[0] and sp["qd"] == [0.0] * 7 and not sp["finished"]
    with pytest.raises(ValueError):
        ctl.tick(q=[math.nan] * 7)  # a measured NaN: nothing advances
    with pytest.raises(ValueError):
        ctl.tick(now_ns=1)  # not this clock
    assert ctl.stats()["states_published"] == 1


def read_task(path):
    rows = [l.split() for l in path.read_text().splitlines() if l.strip() and not l.startswith("#")]
    dof, leg = int(rows[0][0]), float(rows[0][1])
    waypoints = [[float(x) for x in r] for r in rows[1:]]
    assert all(len(w) == dof for w in waypoints)
    return waypoints, leg


def test_a_python_controller_runs_the_reference_task_against_the_service(ssm_bin, procs, tmp_path):
    prefix = unique_prefix("pyctl")
    task = tmp_path / "task.txt"
    Proc(ssm_bin, ["task", "--config", str(CONFIG), "--out", str(task)], tmp_path / "task.log").p.wait(60)
    waypoints, leg = read_task(task)
    report = tmp_path / "serve"
    serve = Proc(
        ssm_bin, ["serve", "--config", str(CONFIG), "--prefix", prefix, "--report", str(report)],
        tmp_path / "serve.log",
    )  # fmt: skip
    procs.append(serve)
    procs.append(Proc(ssm_bin, ["mock-tracker", "--prefix", prefix], tmp_path / "tracker.log"))
    ctl = ssm.Controller(prefix)
    ctl.set_task(waypoints, leg)
    end = time.monotonic() + 60.0
    next_t = time.monotonic()
    sp, stops = None, 0
    while time.monotonic() < end:
        next_t += 0.001
        delay = next_t - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        else:
            next_t = time.monotonic()
        sp = ctl.tick()
        stops += sp["stop_engaged"]
        if sp["finished"]:
            break
    st = ctl.stats()
    del ctl  # its ports go before the service's report
    assert serve.stop() == 0, serve.text()
    service = json.loads((report / "service.json").read_text())
    print(json.dumps({"controller": st, "service_reasons": service["reasons"]}))
    assert sp is not None and sp["finished"], (st, service["reasons"])
    assert st["tasks_finished"] == 1 and st["stops"] == stops >= 1, st
    assert service["reasons"]["danger"] > 0, service["reasons"]
    assert service["reasons"]["invalid_input"] == 0 and service["reasons"]["unknown_path"] == 0

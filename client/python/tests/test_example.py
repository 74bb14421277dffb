"""The example tracker: the sample file is reproducible and valid, and the
replay runs against `ssm serve`."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np

import ssm_client as ssm
from conftest import REPO, unique_prefix
from ssm_client.skeleton import persons_to_capsules
from test_e2e import CONFIG, Proc, procs  # noqa: F401 (fixture)

EXAMPLES = REPO / "client" / "python" / "examples"
SAMPLE = EXAMPLES / "walk_coco17.jsonl"


def test_the_sample_file_is_what_its_generator_writes(tmp_path):
    copy = tmp_path / "make_walk.py"
    copy.write_text((EXAMPLES / "make_walk.py").read_text())
    subprocess.run([sys.executable, str(copy)], check=True, capture_output=True)
    assert (tmp_path / "walk_coco17.jsonl").read_text() == SAMPLE.read_text()


def test_every_frame_of_the_sample_maps_to_a_valid_sample():
    frames = [json.loads(line) for line in SAMPLE.read_text().splitlines()]
    assert len(frames) == 120
    counts = set()
    for fr in frames:
        caps = persons_to_capsules(fr["people"], fmt=fr["format"])
        assert 1 <= len(caps) <= 16 and (caps[:, 6] <= 2.0).all() and np.isfinite(caps).all()
        counts.add(len(caps))
    # Whole person 10; the occluded wrist's sphere at the elbow swallows the
    # upper arm: 9; the last frames (only ankles): the cell capsule, 1.
    assert counts == {10, 9, 1}


def test_the_replay_feeds_the_service(ssm_bin, procs, tmp_path):  # noqa: F811
    prefix = unique_prefix("pyreplay")
    cut = tmp_path / "walk.jsonl"
    cut.write_text("".join(SAMPLE.read_text().splitlines(keepends=True)[:45]))  # 3 s
    procs.append(Proc(ssm_bin, ["serve", "--config", str(CONFIG), "--prefix", prefix], tmp_path / "serve.log"))
    reader = ssm.CommandReader(prefix)
    replay = subprocess.Popen(
        [sys.executable, str(EXAMPLES / "replay_tracker.py"), str(cut), "--prefix", prefix],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    seen = 0
    try:
        end = time.monotonic() + 20
        while time.monotonic() < end and replay.poll() is None:
            cmd = reader.latest()
            if cmd is not None:
                seen = max(seen, cmd.human_seq)
            time.sleep(0.01)
        out, _ = replay.communicate(timeout=20)
    finally:
        if replay.poll() is None:
            replay.kill()
    assert replay.returncode == 0, out
    assert seen >= 10, out  # the service read the replayed samples
    assert "sample" in out and "command: Command(" in out, out

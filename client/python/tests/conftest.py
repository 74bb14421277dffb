"""Shared fixtures: a synthetic person, unique service prefixes, the `ssm`
binary for the end-to-end test."""

from __future__ import annotations

import itertools
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

from ssm_client import skeleton

REPO = pathlib.Path(__file__).resolve().parents[3]
_COUNTER = itertools.count()


def unique_prefix(tag: str) -> str:
    """A service-name prefix no other test (or test process) uses."""
    return f"{tag}_{os.getpid()}_{next(_COUNTER)}"


@pytest.fixture
def prefix(request) -> str:
    return unique_prefix("pytest_" + request.node.name[:20].replace("[", "_").replace("]", ""))


# A standing person facing +x at (x, y), z up, arms hanging; body nodes in m.
NODE_POS = {
    "head": (0.02, 0.0, 1.66),
    "l_shoulder": (0.0, 0.19, 1.45),
    "r_shoulder": (0.0, -0.19, 1.45),
    "l_elbow": (0.05, 0.22, 1.15),
    "r_elbow": (0.05, -0.22, 1.15),
    "l_wrist": (0.25, 0.22, 1.0),
    "r_wrist": (0.25, -0.22, 1.0),
    "l_hip": (0.0, 0.1, 0.95),
    "r_hip": (0.0, -0.1, 0.95),
    "l_knee": (0.02, 0.1, 0.5),
    "r_knee": (0.02, -0.1, 0.5),
    "l_ankle": (0.0, 0.1, 0.08),
    "r_ankle": (0.0, -0.1, 0.08),
}
# Face keypoints around the head node (offsets).
FACE = {
    "nose": (0.09, 0.0, 0.0), "left_eye": (0.07, 0.03, 0.03), "right_eye": (0.07, -0.03, 0.03),
    "left_ear": (-0.01, 0.075, 0.0), "right_ear": (-0.01, -0.075, 0.0),
}  # fmt: skip


def person(fmt="coco17", at=(1.5, 0.0), nodes=None):
    """Keypoints (K, 3) of the synthetic person in `fmt`: body nodes where
    the format has them, head keypoints around the head node (their
    centroid is the head node), extras at their node."""
    f = skeleton.FORMATS[fmt]
    pos = {k: np.array(v, dtype=float) for k, v in (nodes or NODE_POS).items()}
    off = np.array([at[0], at[1], 0.0])
    kp = np.zeros((f.size, 3))
    for node, i in f.nodes.items():
        kp[i] = pos[node]
    face = [f.names[i] for i in f.head]
    offs = np.array([FACE.get(n, (0.0, 0.0, 0.0)) for n in face])
    offs -= offs.mean(axis=0)
    for i, o in zip(f.head, offs):
        kp[i] = pos["head"] + o
    for i, node in f.extras.items():
        if node == "neck":
            kp[i] = 0.5 * (pos["l_shoulder"] + pos["r_shoulder"])
        elif node == "pelvis":
            kp[i] = 0.5 * (pos["l_hip"] + pos["r_hip"])
        else:
            kp[i] = pos[node]
    return kp + off


def true_parts(kp, fmt="coco17", legs=True, margin=0.04):
    """The full-detail capsules of a fully visible person, the head shrunk
    to what every face keypoint's ball contains: the rule says every head
    point lies within `head` of *each* face keypoint, so the true head is
    within the ball at their centroid of radius head - the largest
    keypoint offset (what a cover from any subset must contain)."""
    caps = skeleton.person_to_capsules(kp, fmt=fmt, legs=legs, margin=margin)
    f = skeleton.FORMATS[fmt]
    face = kp[list(f.head)]
    c = face.mean(axis=0)
    spread = np.linalg.norm(face - c, axis=1).max()
    for row in caps:
        if np.allclose(row[0:3], c) and np.allclose(row[3:6], c):
            row[6] -= spread
    return caps


def sample_capsules(caps, rng, n=400, shrink=1e-6):
    """Points inside the union of `caps` (on axes, and at the radius in
    random directions)."""
    caps = np.atleast_2d(caps)
    out = []
    for c in caps:
        t = rng.random(n)[:, None]
        axis = c[0:3] + t * (c[3:6] - c[0:3])
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        rad = (c[6] - shrink) * rng.random(n)[:, None] ** (1 / 3)
        rad[: n // 2] = c[6] - shrink  # half on the surface
        out.append(axis + d * rad)
    return np.concatenate(out)


@pytest.fixture(scope="session")
def ssm_bin() -> pathlib.Path:
    """The `ssm` binary: $SSM_BIN, else `cargo build -p ssm-cli`."""
    env = os.environ.get("SSM_BIN")
    if env:
        return pathlib.Path(env)
    subprocess.run(["cargo", "build", "-q", "-p", "ssm-cli"], cwd=REPO, check=True)
    meta = json.loads(
        subprocess.run(
            ["cargo", "metadata", "--format-version", "1", "--no-deps"],
            cwd=REPO,
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    )
    return pathlib.Path(meta["target_directory"]) / "debug" / "ssm"

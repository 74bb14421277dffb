"""Skeleton keypoints -> human capsules for the ssm service (pure numpy).

Input: per person, K keypoints ``(x, y, z)`` in metres in the robot base
frame, with a confidence each. Output: an ``(n, 7)`` float64 array of
capsules ``[ax, ay, az, bx, by, bz, radius]`` for :meth:`Tracker.publish`.

The body model
--------------
Every format is mapped onto one skeleton: a tree of body nodes (head,
neck = mid-shoulders, shoulders, elbows, wrists, pelvis = mid-hips, hips,
knees, ankles) plus format-specific extra keypoints (neck, spine, clavicle,
hand, heel, toe points) attached to their nearest body node. Each edge
carries the **largest** distance it can span on a 95th-percentile man
(:class:`Body`). The parts published are capsules between two body nodes:

============== ====================== ======================================
part           segment                radius (before ``margin``)
============== ====================== ======================================
head           sphere at head centroid ``head`` 0.23 m
torso          neck -> pelvis         max(``torso`` 0.26, half the measured
                                      shoulder or hip width + 0.05)
upper arm      shoulder -> elbow      ``upper_arm`` 0.07 m
forearm + hand elbow -> wrist         ``hand`` 0.21 m (the hand, bent any
                                      way at the wrist, stays inside)
thigh          hip -> knee            ``thigh`` 0.11 m   (``legs=True``)
shank + foot   knee -> ankle          ``foot`` 0.25 m    (``legs=True``)
============== ====================== ======================================

Missing keypoints
-----------------
A keypoint is *placed* when its confidence is ``>= threshold`` and its
coordinates are finite and within the contract's 100 m. A body node not
placed is *anchored* at the nearest placed node through the skeleton
(Dijkstra over the edge lengths), at a distance ``d`` (the sum of the
largest lengths between them): the true node lies within ``d`` of its
anchor. A part between nodes ``u`` and ``v`` is then published as the
capsule between their anchors with radius ``r + max(d_u, d_v)``, which
contains the true part (each point ``(1-t)·u + t·v`` is within
``(1-t)·d_u + t·d_v`` of ``(1-t)·a_u + t·a_v``). So a missing wrist gives
a sphere at the elbow of radius forearm + hand (0.31 + 0.21 m); a missing
elbow and wrist a sphere at the shoulder of the arm's full reach
(0.40 + 0.31 + 0.21 m); a missing head a sphere at the neck of radius
0.30 + 0.23 m. Neck and pelvis are the midpoints of the shoulders and hips
when both are placed, otherwise they are anchored like any node.

A person with no placed keypoint, or one whose cover would need a radius
above the contract's 2 m, is published as one **cell capsule**: a sphere
of 2 m at ``cell_center`` (default the robot base, the origin). Every
robot zone meets it, so the service answers ``danger`` and stops the robot
whenever it moves, until the person can be placed again.

Several people
--------------
People are concatenated. If more than ``max_capsules`` (16) capsules would
result, people are coarsened one at a time, the one farthest from
``cell_center`` first: full parts -> one capsule per group (head + torso,
each arm, each leg) -> one bounding capsule per person. Past that (more
than 16 people) the two nearest bounding capsules are merged until the
count fits. Every coarser capsule contains the finer ones: nobody is
dropped and no covered point is uncovered.
"""

from __future__ import annotations

import dataclasses
import heapq
from typing import Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

__all__ = [
    "Body",
    "FORMATS",
    "KeypointFormat",
    "MAX_CAPSULES",
    "MAX_COORDINATE",
    "MAX_RADIUS",
    "bounding_capsule",
    "capsule_distance",
    "cell_capsule",
    "covered",
    "person_to_capsules",
    "persons_to_capsules",
]

#: Capacity of a human sample (contract ``MAX_HUMAN_CAPSULES``).
MAX_CAPSULES = 16
#: Largest radius the service accepts, m (``inputs.max_human_radius``).
MAX_RADIUS = 2.0
#: Largest |coordinate| the service accepts, m (``inputs.max_coordinate``).
MAX_COORDINATE = 100.0


@dataclasses.dataclass(frozen=True)
class Body:
    """Body dimensions, m: radii of the parts and the largest length of each
    skeleton edge.

    Sources: Pheasant & Haslegrave, *Bodyspace* (3rd ed., 2006), British
    adults 19-65, 95th percentile men: shoulder breadth (bideltoid) 510 mm,
    head length 205 mm, hand length 205 mm, hand breadth 95 mm,
    shoulder-elbow length 395 mm (US: 400), elbow-fingertip length 510 mm,
    clothing correction for shoulder breadth 10 mm indoor / 40 mm heavy
    outdoor. Values not in that table (limb circumferences, joint-centre
    distances, foot reach) are rounded-up estimates, marked ``est.``.
    """

    #: Any head point lies within this of any face keypoint: head length
    #: 205 mm + 25 mm nose.
    head: float = 0.23
    #: Torso radius floor: half the bideltoid breadth 510 mm, rounded up.
    torso: float = 0.26
    #: Upper-arm radius (est.: flexed upper-arm girth ~0.40 m / 2π, rounded up).
    upper_arm: float = 0.07
    #: Forearm-with-hand radius around elbow -> wrist: hand length 205 mm,
    #: rounded up (covers the hand at any wrist angle; forearm girth is less).
    hand: float = 0.21
    #: Thigh radius (est.: thigh girth ~0.66 m / 2π, rounded up).
    thigh: float = 0.11
    #: Shank-with-foot radius around knee -> ankle (est.: ankle joint to toe
    #: tip of a ~290 mm foot, rounded up).
    foot: float = 0.25
    #: Added to a measured half shoulder / hip width (deltoid / hip soft tissue).
    tissue: float = 0.05
    #: Edge lengths (largest joint-centre distances).
    head_neck: float = 0.30  #: face keypoints to mid-shoulders (est.)
    neck_shoulder: float = 0.22  #: half the biacromial breadth (est. ~430 mm)
    neck_pelvis: float = 0.60  #: mid-shoulders to mid-hips (est.)
    pelvis_hip: float = 0.12  #: half the hip-joint distance (est.)
    upper_arm_length: float = 0.40  #: shoulder-elbow length 395 mm (US 400 mm)
    forearm_length: float = 0.31  #: elbow-fingertip 510 mm - hand 205 mm, rounded up
    thigh_length: float = 0.50  #: hip joint to knee joint (est.)
    shank_length: float = 0.50  #: knee joint to ankle joint (est.)
    extra: float = 0.25  #: a format's extra keypoint (hand, spine, heel ...) to its node


# ---------------------------------------------------------------- formats

#: The body nodes of the common skeleton.
NODES = (
    "head", "neck", "l_shoulder", "r_shoulder", "l_elbow", "r_elbow",
    "l_wrist", "r_wrist", "pelvis", "l_hip", "r_hip", "l_knee", "r_knee",
    "l_ankle", "r_ankle",
)  # fmt: skip


@dataclasses.dataclass(frozen=True)
class KeypointFormat:
    """A tracker's keypoint layout: ``names[i]`` is keypoint ``i``;
    ``nodes`` maps a body node to its keypoint index; ``head`` lists the
    face/head keypoints averaged into the head node; ``extras`` attaches
    further keypoints to a node (used only to anchor a missing node)."""

    name: str
    names: Tuple[str, ...]
    nodes: Mapping[str, int]
    head: Tuple[int, ...]
    extras: Mapping[int, str]

    @property
    def size(self) -> int:
        """Keypoints per person."""
        return len(self.names)

    def index(self, name: str) -> int:
        """Index of keypoint ``name``."""
        return self.names.index(name)


def _fmt(
    name: str,
    names: Sequence[str],
    nodes: Mapping[str, str],
    head: Sequence[str],
    extras: Mapping[str, str],
) -> KeypointFormat:
    ix = {n: i for i, n in enumerate(names)}
    return KeypointFormat(
        name=name,
        names=tuple(names),
        nodes={k: ix[v] for k, v in nodes.items()},
        head=tuple(ix[h] for h in head),
        extras={ix[k]: v for k, v in extras.items()},
    )


_LIMBS = {
    "l_shoulder": "left_shoulder", "r_shoulder": "right_shoulder",
    "l_elbow": "left_elbow", "r_elbow": "right_elbow",
    "l_wrist": "left_wrist", "r_wrist": "right_wrist",
    "l_hip": "left_hip", "r_hip": "right_hip",
    "l_knee": "left_knee", "r_knee": "right_knee",
    "l_ankle": "left_ankle", "r_ankle": "right_ankle",
}  # fmt: skip

COCO17 = _fmt(
    "coco17",
    [
        "nose", "left_eye", "right_eye", "left_ear", "right_ear",
        "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
        "left_wrist", "right_wrist", "left_hip", "right_hip",
        "left_knee", "right_knee", "left_ankle", "right_ankle",
    ],
    _LIMBS,
    ["nose", "left_eye", "right_eye", "left_ear", "right_ear"],
    {},
)  # fmt: skip

MEDIAPIPE33 = _fmt(
    "mediapipe33",
    [
        "nose", "left_eye_inner", "left_eye", "left_eye_outer",
        "right_eye_inner", "right_eye", "right_eye_outer", "left_ear",
        "right_ear", "mouth_left", "mouth_right", "left_shoulder",
        "right_shoulder", "left_elbow", "right_elbow", "left_wrist",
        "right_wrist", "left_pinky", "right_pinky", "left_index",
        "right_index", "left_thumb", "right_thumb", "left_hip", "right_hip",
        "left_knee", "right_knee", "left_ankle", "right_ankle", "left_heel",
        "right_heel", "left_foot_index", "right_foot_index",
    ],
    _LIMBS,
    ["nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner",
     "right_eye", "right_eye_outer", "left_ear", "right_ear", "mouth_left",
     "mouth_right"],
    {
        "left_pinky": "l_wrist", "left_index": "l_wrist", "left_thumb": "l_wrist",
        "right_pinky": "r_wrist", "right_index": "r_wrist", "right_thumb": "r_wrist",
        "left_heel": "l_ankle", "left_foot_index": "l_ankle",
        "right_heel": "r_ankle", "right_foot_index": "r_ankle",
    },
)  # fmt: skip

_K4A = [
    "pelvis", "spine_navel", "spine_chest", "neck", "clavicle_left",
    "shoulder_left", "elbow_left", "wrist_left", "hand_left", "handtip_left",
    "thumb_left", "clavicle_right", "shoulder_right", "elbow_right",
    "wrist_right", "hand_right", "handtip_right", "thumb_right", "hip_left",
    "knee_left", "ankle_left", "foot_left", "hip_right", "knee_right",
    "ankle_right", "foot_right", "head", "nose", "eye_left", "ear_left",
    "eye_right", "ear_right",
]  # fmt: skip
_K4A_NODES = {
    "l_shoulder": "shoulder_left", "r_shoulder": "shoulder_right",
    "l_elbow": "elbow_left", "r_elbow": "elbow_right",
    "l_wrist": "wrist_left", "r_wrist": "wrist_right",
    "l_hip": "hip_left", "r_hip": "hip_right",
    "l_knee": "knee_left", "r_knee": "knee_right",
    "l_ankle": "ankle_left", "r_ankle": "ankle_right",
}  # fmt: skip
_K4A_EXTRAS = {
    "pelvis": "pelvis", "spine_navel": "pelvis", "spine_chest": "neck",
    "neck": "neck", "clavicle_left": "neck", "clavicle_right": "neck",
    "hand_left": "l_wrist", "handtip_left": "l_wrist", "thumb_left": "l_wrist",
    "hand_right": "r_wrist", "handtip_right": "r_wrist", "thumb_right": "r_wrist",
    "foot_left": "l_ankle", "foot_right": "r_ankle",
}  # fmt: skip
_K4A_HEAD = ["head", "nose", "eye_left", "ear_left", "eye_right", "ear_right"]

#: Azure Kinect Body Tracking SDK, ``k4abt_joint_id_t`` (32 joints).
#: Its confidence is a level 0..3 (none, low, medium, high): pass
#: ``level / 3`` with e.g. ``threshold=0.5`` (medium and high).
KINECT32 = _fmt("kinect32", _K4A, _K4A_NODES, _K4A_HEAD, _K4A_EXTRAS)

#: ZED SDK ``BODY_34`` (the Kinect layout plus both heels).
ZED34 = _fmt(
    "zed34",
    _K4A + ["heel_left", "heel_right"],
    _K4A_NODES,
    _K4A_HEAD,
    {**_K4A_EXTRAS, "heel_left": "l_ankle", "heel_right": "r_ankle"},
)

#: ZED SDK ``BODY_38``.
ZED38 = _fmt(
    "zed38",
    [
        "pelvis", "spine_1", "spine_2", "spine_3", "neck", "nose",
        "left_eye", "right_eye", "left_ear", "right_ear", "left_clavicle",
        "right_clavicle", "left_shoulder", "right_shoulder", "left_elbow",
        "right_elbow", "left_wrist", "right_wrist", "left_hip", "right_hip",
        "left_knee", "right_knee", "left_ankle", "right_ankle",
        "left_big_toe", "right_big_toe", "left_small_toe", "right_small_toe",
        "left_heel", "right_heel", "left_hand_thumb_4", "right_hand_thumb_4",
        "left_hand_index_1", "right_hand_index_1", "left_hand_middle_4",
        "right_hand_middle_4", "left_hand_pinky_1", "right_hand_pinky_1",
    ],
    _LIMBS,
    ["nose", "left_eye", "right_eye", "left_ear", "right_ear"],
    {
        "pelvis": "pelvis", "spine_1": "pelvis", "spine_2": "neck",
        "spine_3": "neck", "neck": "neck", "left_clavicle": "neck",
        "right_clavicle": "neck",
        "left_big_toe": "l_ankle", "left_small_toe": "l_ankle", "left_heel": "l_ankle",
        "right_big_toe": "r_ankle", "right_small_toe": "r_ankle", "right_heel": "r_ankle",
        "left_hand_thumb_4": "l_wrist", "left_hand_index_1": "l_wrist",
        "left_hand_middle_4": "l_wrist", "left_hand_pinky_1": "l_wrist",
        "right_hand_thumb_4": "r_wrist", "right_hand_index_1": "r_wrist",
        "right_hand_middle_4": "r_wrist", "right_hand_pinky_1": "r_wrist",
    },
)  # fmt: skip

#: The layouts by name. COCO-17 is the layout of OpenPose's COCO model,
#: MMPose's and YOLO-pose's COCO keypoints.
FORMATS: Dict[str, KeypointFormat] = {
    f.name: f for f in (COCO17, MEDIAPIPE33, KINECT32, ZED34, ZED38)
}
FORMATS["openpose_coco"] = COCO17
FORMATS["yolo_pose"] = COCO17
FORMATS["mmpose_coco"] = COCO17


# ---------------------------------------------------------------- geometry


def _seg_dist(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of points ``p`` (m, 3) to the segment a-b."""
    ab = b - a
    den = float(ab @ ab)
    if den <= 0.0:
        return np.linalg.norm(p - a, axis=-1)
    t = np.clip(((p - a) @ ab) / den, 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def capsule_distance(points, capsules) -> np.ndarray:
    """Signed distance of each point to the union of ``capsules`` (negative
    or zero: inside). ``points`` (m, 3), ``capsules`` (n, 7)."""
    p = np.atleast_2d(np.asarray(points, dtype=np.float64))
    c = np.atleast_2d(np.asarray(capsules, dtype=np.float64))
    if c.size == 0:
        return np.full(len(p), np.inf)
    d = np.stack([_seg_dist(p, r[0:3], r[3:6]) - r[6] for r in c])
    return d.min(axis=0)


def covered(points, capsules, tol: float = 1e-9) -> np.ndarray:
    """Whether each point lies inside the union of ``capsules``."""
    return capsule_distance(points, capsules) <= tol


def _contains(outer: np.ndarray, inner: np.ndarray, tol: float = 1e-12) -> bool:
    """Capsule ``inner`` inside capsule ``outer`` (both end balls inside,
    which suffices: a capsule is the convex hull of its end balls)."""
    ends = np.stack([inner[0:3], inner[3:6]])
    return bool(np.all(_seg_dist(ends, outer[0:3], outer[3:6]) + inner[6] <= outer[6] + tol))


def bounding_capsule(capsules) -> np.ndarray:
    """One capsule containing every capsule of ``capsules`` (n, 7): its axis
    the principal direction of the end points, its radius the largest
    end-point distance plus radius."""
    c = np.atleast_2d(np.asarray(capsules, dtype=np.float64))
    ends = np.concatenate([c[:, 0:3], c[:, 3:6]])
    radii = np.concatenate([c[:, 6], c[:, 6]])
    centre = ends.mean(axis=0)
    x = ends - centre
    if np.allclose(x, 0.0):
        return np.concatenate([centre, centre, [radii.max()]])
    axis = np.linalg.svd(x, full_matrices=False)[2][0]
    t = x @ axis
    best = None
    # The axis spans the projections; shrinking it towards the centre can
    # give a smaller radius: take the best of a few.
    for f in (1.0, 0.75, 0.5, 0.25, 0.0):
        a = centre + f * t.min() * axis
        b = centre + f * t.max() * axis
        r = float(np.max(_seg_dist(ends, a, b) + radii))
        if best is None or r < best[6]:
            best = np.concatenate([a, b, [r]])
    assert best is not None
    return best


def cell_capsule(cell_center=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The capsule of a person that cannot be placed: a sphere of the
    contract's largest radius (2 m) at ``cell_center``."""
    c = np.asarray(cell_center, dtype=np.float64).reshape(3)
    return np.concatenate([c, c, [MAX_RADIUS]])


# ---------------------------------------------------------------- one person

# Part: (name, group, node u, node v, radius attribute of Body, is a leg).
_PARTS = (
    ("head", "upper", "head", "head", "head", False),
    ("torso", "upper", "neck", "pelvis", "torso", False),
    ("l_upper_arm", "l_arm", "l_shoulder", "l_elbow", "upper_arm", False),
    ("r_upper_arm", "r_arm", "r_shoulder", "r_elbow", "upper_arm", False),
    ("l_forearm", "l_arm", "l_elbow", "l_wrist", "hand", False),
    ("r_forearm", "r_arm", "r_elbow", "r_wrist", "hand", False),
    ("l_thigh", "l_leg", "l_hip", "l_knee", "thigh", True),
    ("r_thigh", "r_leg", "r_hip", "r_knee", "thigh", True),
    ("l_shank", "l_leg", "l_knee", "l_ankle", "foot", True),
    ("r_shank", "r_leg", "r_knee", "r_ankle", "foot", True),
)


def _edges(body: Body) -> List[Tuple[str, str, float]]:
    return [
        ("head", "neck", body.head_neck),
        ("neck", "l_shoulder", body.neck_shoulder),
        ("neck", "r_shoulder", body.neck_shoulder),
        ("neck", "pelvis", body.neck_pelvis),
        ("pelvis", "l_hip", body.pelvis_hip),
        ("pelvis", "r_hip", body.pelvis_hip),
        ("l_shoulder", "l_elbow", body.upper_arm_length),
        ("r_shoulder", "r_elbow", body.upper_arm_length),
        ("l_elbow", "l_wrist", body.forearm_length),
        ("r_elbow", "r_wrist", body.forearm_length),
        ("l_hip", "l_knee", body.thigh_length),
        ("r_hip", "r_knee", body.thigh_length),
        ("l_knee", "l_ankle", body.shank_length),
        ("r_knee", "r_ankle", body.shank_length),
    ]


def _as_format(fmt: Union[str, KeypointFormat]) -> KeypointFormat:
    if isinstance(fmt, KeypointFormat):
        return fmt
    try:
        return FORMATS[fmt]
    except KeyError:
        raise ValueError(f"unknown keypoint format {fmt!r}; one of {sorted(FORMATS)}") from None


def _placed(kp: np.ndarray, conf: np.ndarray, threshold: float) -> np.ndarray:
    finite = np.all(np.isfinite(kp), axis=1) & np.isfinite(conf)
    inside = np.all(np.abs(np.where(finite[:, None], kp, 0.0)) <= MAX_COORDINATE, axis=1)
    return finite & inside & (conf >= threshold)


def _parts(
    kp: np.ndarray,
    ok: np.ndarray,
    f: KeypointFormat,
    body: Body,
    legs: bool,
    margin: float,
) -> Optional[List[Tuple[str, np.ndarray]]]:
    """The parts of one person as (group, capsule); None if nothing is
    placed."""
    pos: Dict[str, np.ndarray] = {}
    for node, i in f.nodes.items():
        if ok[i]:
            pos[node] = kp[i]
    face = [i for i in f.head if ok[i]]
    if face:
        pos["head"] = kp[face].mean(axis=0)
    if "l_shoulder" in pos and "r_shoulder" in pos:
        pos["neck"] = 0.5 * (pos["l_shoulder"] + pos["r_shoulder"])
    if "l_hip" in pos and "r_hip" in pos:
        pos["pelvis"] = 0.5 * (pos["l_hip"] + pos["r_hip"])
    # The graph: body edges, and each placed extra keypoint as a leaf.
    adj: Dict[str, List[Tuple[str, float]]] = {n: [] for n in NODES}
    for u, v, w in _edges(body):
        adj[u].append((v, w))
        adj[v].append((u, w))
    for i, node in f.extras.items():
        if ok[i]:
            leaf = f"extra:{i}"
            pos[leaf] = kp[i]
            adj[leaf] = [(node, body.extra)]
            adj[node].append((leaf, body.extra))
    if not pos:
        return None
    # Multi-source Dijkstra: every node's nearest placed node and distance.
    dist: Dict[str, float] = {}
    anchor: Dict[str, str] = {}
    heap = [(0.0, n, n) for n in sorted(pos)]
    heapq.heapify(heap)
    while heap:
        d, n, a = heapq.heappop(heap)
        if n in dist:
            continue
        dist[n], anchor[n] = d, a
        for m, w in adj[n]:
            if m not in dist:
                heapq.heappush(heap, (d + w, m, a))
    # Torso radius from the measured widths.
    torso = body.torso
    for l, r in (("l_shoulder", "r_shoulder"), ("l_hip", "r_hip")):
        if l in pos and r in pos:
            torso = max(torso, 0.5 * float(np.linalg.norm(pos[l] - pos[r])) + body.tissue)
    out: List[Tuple[str, np.ndarray]] = []
    for _name, group, u, v, attr, is_leg in _PARTS:
        if is_leg and not legs:
            continue
        r = torso if attr == "torso" else float(getattr(body, attr))
        r += margin + max(dist[u], dist[v])
        cap = np.concatenate([pos[anchor[u]], pos[anchor[v]], [r]])
        out.append((group, cap))
    return out


def _dedupe(caps: List[np.ndarray]) -> List[np.ndarray]:
    """Drop capsules contained in another one (keeps the first of equals)."""
    keep: List[np.ndarray] = []
    for i, c in enumerate(caps):
        inside = any(
            _contains(o, c) and (not _contains(c, o) or j < i)
            for j, o in enumerate(caps)
            if j != i
        )
        if not inside:
            keep.append(c)
    return keep


class _Person:
    """One person's capsules at three levels of detail."""

    def __init__(self, parts: Optional[List[Tuple[str, np.ndarray]]], cell: np.ndarray):
        self.unplaceable = parts is None
        if parts is None:
            self.levels = [[cell]]
        else:
            full = _dedupe([c for _, c in parts])
            groups: Dict[str, List[np.ndarray]] = {}
            for g, c in parts:
                groups.setdefault(g, []).append(c)
            grouped = _dedupe([bounding_capsule(np.stack(cs)) for cs in groups.values()])
            single = [bounding_capsule(np.stack(full))]
            self.levels = [full, grouped, single]
            if max(c[6] for c in full) > MAX_RADIUS:
                self.unplaceable = True
                self.levels = [[cell]]
        # A coarser level whose radius exceeds the contract cannot be sent.
        self.levels = [lv for lv in self.levels if max(c[6] for c in lv) <= MAX_RADIUS]
        self.level = 0

    @property
    def caps(self) -> List[np.ndarray]:
        return self.levels[self.level]


def person_to_capsules(
    keypoints,
    confidence=None,
    fmt: Union[str, KeypointFormat] = "coco17",
    threshold: float = 0.5,
    *,
    legs: bool = True,
    margin: float = 0.04,
    cell_center=(0.0, 0.0, 0.0),
    body: Body = Body(),
) -> np.ndarray:
    """The capsules of one person at full detail, ``(n, 7)``; see
    :func:`persons_to_capsules` for the arguments."""
    return persons_to_capsules(
        [keypoints],
        None if confidence is None else [confidence],
        fmt,
        threshold,
        legs=legs,
        margin=margin,
        cell_center=cell_center,
        body=body,
        max_capsules=10**9,
    )


def persons_to_capsules(
    keypoints,
    confidence=None,
    fmt: Union[str, KeypointFormat] = "coco17",
    threshold: float = 0.5,
    *,
    legs: bool = True,
    margin: float = 0.04,
    cell_center=(0.0, 0.0, 0.0),
    body: Body = Body(),
    max_capsules: int = MAX_CAPSULES,
) -> np.ndarray:
    """Capsules ``(n, 7)`` covering every person, at most ``max_capsules``.

    ``keypoints``: ``(P, K, 3)`` or ``(P, K, 4)`` (the 4th column the
    confidence), or a list of ``(K, 3|4)`` arrays; metres, robot base
    frame. ``confidence``: ``(P, K)`` (overrides a 4th column); without
    either, every finite keypoint counts as confident. ``fmt``: a name of
    :data:`FORMATS` or a :class:`KeypointFormat`. ``threshold``: the
    confidence a keypoint needs to be placed. ``legs``: publish thighs and
    shanks (default True). ``margin``: added to every radius (default
    0.04 m: heavy-clothing correction). ``cell_center``: centre of the
    capsule of a person that cannot be placed (default: the robot base).
    Zero people gives an empty ``(0, 7)`` array ("nobody seen").
    """
    f = _as_format(fmt)
    if not (np.isfinite(threshold) and np.isfinite(margin) and margin >= 0.0):
        raise ValueError("threshold and margin must be finite, margin >= 0")
    people = [np.asarray(p, dtype=np.float64) for p in keypoints]
    if confidence is not None:
        confs = [np.asarray(c, dtype=np.float64).reshape(-1) for c in confidence]
        if len(confs) != len(people):
            raise ValueError(f"{len(people)} people but {len(confs)} confidence rows")
    else:
        confs = [None] * len(people)
    cell = cell_capsule(cell_center)
    persons: List[_Person] = []
    for i, (p, c) in enumerate(zip(people, confs)):
        if p.ndim != 2 or p.shape[0] != f.size or p.shape[1] not in (3, 4):
            raise ValueError(
                f"person {i}: keypoints of shape {p.shape}; format {f.name} needs ({f.size}, 3) or ({f.size}, 4)"
            )
        if c is None:
            c = p[:, 3] if p.shape[1] == 4 else np.ones(f.size)
        if c.shape != (f.size,):
            raise ValueError(f"person {i}: {c.shape[0]} confidences for {f.size} keypoints")
        kp = p[:, :3]
        ok = _placed(kp, c, threshold)
        persons.append(_Person(_parts(kp, ok, f, body, legs, margin), cell))
    return _fit(persons, max_capsules, cell)


def _fit(persons: List[_Person], max_capsules: int, cell: np.ndarray) -> np.ndarray:
    def total() -> int:
        return sum(len(p.caps) for p in persons)

    # Unplaceable people share the one cell capsule.
    cells = [p for p in persons if p.unplaceable]
    placed = [p for p in persons if not p.unplaceable]
    persons = placed + cells[:1]

    def far(p: _Person) -> float:
        return float(capsule_distance(cell[None, 0:3], np.stack(p.caps))[0])

    while total() > max_capsules:
        coarsen = [p for p in persons if p.level + 1 < len(p.levels)]
        if not coarsen:
            break
        # The farthest person from the cell centre first, then the biggest.
        p = max(coarsen, key=lambda p: (far(p), len(p.caps)))
        p.level += 1
    caps = [c for p in persons for c in p.caps]
    while len(caps) > max_capsules:
        # More people than capsules: merge the two nearest.
        best = None
        for i in range(len(caps)):
            for j in range(i + 1, len(caps)):
                m = bounding_capsule(np.stack([caps[i], caps[j]]))
                if best is None or m[6] < best[0][6]:
                    best = (m, i, j)
        assert best is not None
        m, i, j = best
        if m[6] > MAX_RADIUS:
            return cell[None, :].copy()
        caps = [c for k, c in enumerate(caps) if k not in (i, j)] + [m]
    if not caps:
        return np.zeros((0, 7))
    return np.stack(caps)

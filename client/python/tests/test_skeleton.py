"""The keypoint -> capsule mapping: geometry, confidence, missing parts,
unplaceable people, several people and the 16-capsule limit, formats."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import NODE_POS, person, sample_capsules, true_parts
from ssm_client import skeleton
from ssm_client.skeleton import Body, covered, persons_to_capsules

B = Body()
M = 0.04  # the default margin
COCO = skeleton.COCO17


def conf_all(fmt="coco17", value=1.0):
    return np.full(skeleton.FORMATS[fmt].size, value)


def find(caps, a, b, tol=1e-9):
    """The capsule with ends a and b (either order)."""
    for c in caps:
        if (np.allclose(c[0:3], a, atol=tol) and np.allclose(c[3:6], b, atol=tol)) or (
            np.allclose(c[0:3], b, atol=tol) and np.allclose(c[3:6], a, atol=tol)
        ):
            return c
    raise AssertionError(f"no capsule {a} - {b} in\n{np.round(caps, 3)}")


def node(kp, name):
    return kp[COCO.nodes[name]]


def test_capsule_ends_sit_on_the_keypoints_with_the_documented_radii():
    kp = person()
    sut = persons_to_capsules([kp])
    assert sut.shape == (10, 7)
    neck = 0.5 * (node(kp, "l_shoulder") + node(kp, "r_shoulder"))
    pelvis = 0.5 * (node(kp, "l_hip") + node(kp, "r_hip"))
    head = kp[list(COCO.head)].mean(axis=0)
    width = np.linalg.norm(node(kp, "l_shoulder") - node(kp, "r_shoulder"))
    assert find(sut, head, head)[6] == pytest.approx(B.head + M)
    assert find(sut, neck, pelvis)[6] == pytest.approx(max(B.torso, width / 2 + B.tissue) + M)
    for s in "lr":
        assert find(sut, node(kp, f"{s}_shoulder"), node(kp, f"{s}_elbow"))[6] == pytest.approx(B.upper_arm + M)
        assert find(sut, node(kp, f"{s}_elbow"), node(kp, f"{s}_wrist"))[6] == pytest.approx(B.hand + M)
        assert find(sut, node(kp, f"{s}_hip"), node(kp, f"{s}_knee"))[6] == pytest.approx(B.thigh + M)
        assert find(sut, node(kp, f"{s}_knee"), node(kp, f"{s}_ankle"))[6] == pytest.approx(B.foot + M)


def test_wide_shoulders_widen_the_torso():
    nodes = dict(NODE_POS, l_shoulder=(0.0, 0.3, 1.45), r_shoulder=(0.0, -0.3, 1.45))
    sut = persons_to_capsules([person(nodes=nodes)], margin=0.0)
    assert sut[:, 6].max() == pytest.approx(0.3 + B.tissue)


def test_legs_are_optional():
    sut = persons_to_capsules([person()], legs=False)
    assert sut.shape == (6, 7)
    knee = node(person(), "l_knee")
    assert not covered(knee[None], sut)[0]


def test_the_forearm_capsule_reaches_past_the_wrist_for_any_hand_angle():
    kp = person()
    sut = persons_to_capsules([kp], margin=0.0)
    e, w = node(kp, "l_elbow"), node(kp, "l_wrist")
    u = (w - e) / np.linalg.norm(w - e)
    v = np.cross(u, [0.0, 0.0, 1.0])
    v /= np.linalg.norm(v)
    hand = 0.2  # a 95th-percentile hand is 0.205 m
    tips = [w + hand * u, w + hand * v, w - hand * v, w + hand * (u + v) / np.sqrt(2)]
    assert covered(np.array(tips), sut).all()
    assert not covered((w + 0.3 * u)[None], sut)[0]


def test_a_low_confidence_wrist_is_treated_as_missing():
    kp = person()
    conf = conf_all()
    conf[COCO.nodes["l_wrist"]] = 0.3
    sut = persons_to_capsules([kp], [conf], threshold=0.5)
    w, e = node(kp, "l_wrist"), node(kp, "l_elbow")
    assert not any(np.allclose(c[0:3], w) or np.allclose(c[3:6], w) for c in sut)
    # The forearm and hand: a sphere at the elbow, forearm + hand long.
    assert find(sut, e, e)[6] == pytest.approx(B.forearm_length + B.hand + M)
    # At threshold 0.3 the wrist is placed again.
    again = persons_to_capsules([kp], [conf], threshold=0.3)
    find(again, e, w)


def test_a_nan_keypoint_is_missing_and_its_confidence_ignored():
    kp = person()
    kp[COCO.nodes["r_elbow"]] = np.nan
    sut = persons_to_capsules([kp])
    assert np.isfinite(sut).all()
    s, w = node(kp, "r_shoulder"), node(kp, "r_wrist")
    # The elbow is anchored at the wrist (0.31 m away, nearer than the
    # shoulder's 0.40 m): upper arm shoulder -> wrist, widened by 0.31 m.
    assert find(sut, s, w)[6] == pytest.approx(B.upper_arm + B.forearm_length + M)
    assert find(sut, w, w)[6] == pytest.approx(B.hand + B.forearm_length + M)


def test_a_missing_elbow_and_wrist_give_the_arms_full_reach_at_the_shoulder():
    kp = person()
    conf = conf_all()
    conf[[COCO.nodes["l_elbow"], COCO.nodes["l_wrist"]]] = 0.0
    sut = persons_to_capsules([kp], [conf])
    s = node(kp, "l_shoulder")
    reach = B.upper_arm_length + B.forearm_length + B.hand + M
    assert find(sut, s, s)[6] == pytest.approx(reach)


# Subsets of hidden keypoints; the published capsules must contain every
# point of every true part (the full-detail capsules of the whole person).
HIDDEN = [
    ["l_wrist"],
    ["l_elbow"],
    ["l_elbow", "l_wrist"],
    ["l_shoulder"],
    ["l_shoulder", "r_shoulder"],
    ["l_shoulder", "l_elbow", "l_wrist"],
    ["head"],
    ["l_hip", "r_hip"],
    ["l_knee", "r_ankle"],
    ["head", "l_shoulder", "r_shoulder", "l_hip"],
]


@pytest.mark.parametrize("hidden", HIDDEN, ids=["+".join(h) for h in HIDDEN])
def test_missing_parts_widen_their_neighbours_so_the_true_body_stays_covered(hidden):
    rng = np.random.default_rng(1)
    kp = person()
    truth = true_parts(kp)
    conf = conf_all()
    for h in hidden:
        if h == "head":
            conf[list(COCO.head)] = 0.0
        else:
            conf[COCO.nodes[h]] = 0.0
    sut = persons_to_capsules([kp], [conf])
    pts = sample_capsules(truth, rng)
    assert covered(pts, sut).all(), np.round(sut, 3)


def _random_person(rng):
    """A random pose whose joint distances respect the Body maxima."""

    def step(p, lo, hi):
        d = rng.normal(size=3)
        return p + d / np.linalg.norm(d) * rng.uniform(lo, hi)

    neck = rng.uniform(-2, 2, size=3) + [0, 0, 1.4]
    n = {}
    half = rng.normal(size=3)
    half = half / np.linalg.norm(half) * rng.uniform(0.12, B.neck_shoulder)
    n["l_shoulder"], n["r_shoulder"] = neck + half, neck - half
    n["head"] = step(neck, 0.15, B.head_neck)
    pelvis = step(neck, 0.35, B.neck_pelvis)
    hh = rng.normal(size=3)
    hh = hh / np.linalg.norm(hh) * rng.uniform(0.05, B.pelvis_hip)
    n["l_hip"], n["r_hip"] = pelvis + hh, pelvis - hh
    for s in "lr":
        n[f"{s}_elbow"] = step(n[f"{s}_shoulder"], 0.2, B.upper_arm_length)
        n[f"{s}_wrist"] = step(n[f"{s}_elbow"], 0.2, B.forearm_length)
        n[f"{s}_knee"] = step(n[f"{s}_hip"], 0.3, B.thigh_length)
        n[f"{s}_ankle"] = step(n[f"{s}_knee"], 0.3, B.shank_length)
    return person(nodes=n, at=(0.0, 0.0))


def test_random_poses_with_random_missing_keypoints_stay_covered():
    rng = np.random.default_rng(7)
    for trial in range(150):
        kp = _random_person(rng)
        truth = true_parts(kp)
        conf = (rng.random(COCO.size) > rng.uniform(0.1, 0.7)).astype(float)
        sut = persons_to_capsules([kp], [conf])
        assert len(sut) <= 16
        if np.allclose(sut, skeleton.cell_capsule()):
            continue  # unplaceable: the service stops
        pts = sample_capsules(truth, rng, n=100)
        assert covered(pts, sut).all(), (trial, conf)


def test_a_person_with_nothing_placeable_becomes_the_cell_capsule():
    kp = person()
    sut = persons_to_capsules([kp], [conf_all(value=0.1)])
    assert sut.shape == (1, 7)
    np.testing.assert_array_equal(sut[0], [0, 0, 0, 0, 0, 0, 2.0])
    moved = persons_to_capsules([kp], [conf_all(value=0.1)], cell_center=(0.2, 0.0, 0.5))
    np.testing.assert_array_equal(moved[0], [0.2, 0, 0.5, 0.2, 0, 0.5, 2.0])


def test_a_person_whose_cover_would_exceed_2_m_becomes_the_cell_capsule():
    kp = person()
    conf = np.zeros(COCO.size)
    conf[COCO.nodes["l_ankle"]] = 1.0  # the head is 2 m of skeleton away
    sut = persons_to_capsules([kp], [conf])
    np.testing.assert_array_equal(sut, skeleton.cell_capsule()[None])


def test_an_unplaceable_person_does_not_hide_the_others():
    a, b = person(at=(1.5, 0.0)), person(at=(-1.5, 1.0))
    sut = persons_to_capsules([a, b], [conf_all(), conf_all(value=0.0)])
    assert len(sut) == 11
    assert any(np.allclose(c, skeleton.cell_capsule()) for c in sut)
    assert covered(sample_capsules(true_parts(a), np.random.default_rng(0)), sut).all()


def test_several_people_are_concatenated():
    people = [person(at=(1.5, 0.0)), person(at=(-1.5, 0.5))]
    sut = persons_to_capsules(people, legs=False)
    assert len(sut) == 12
    for p in people:
        assert covered(sample_capsules(true_parts(p, legs=False), np.random.default_rng(0)), sut).all()


@pytest.mark.parametrize("count", [2, 3, 5, 16, 20])
def test_more_capsules_than_16_are_merged_without_dropping_anyone(count):
    rng = np.random.default_rng(count)
    people = [person(at=(2.0 * np.cos(k), 2.0 * np.sin(k) + 0.1 * k)) for k in range(count)]
    sut = persons_to_capsules(people)
    assert 1 <= len(sut) <= 16
    assert (sut[:, 6] <= 2.0).all()
    for p in people:
        pts = sample_capsules(true_parts(p), rng, n=60)
        assert covered(pts, sut).all()


def test_the_person_nearest_the_robot_keeps_full_detail_longest():
    near, far1, far2 = person(at=(0.8, 0.0)), person(at=(3.0, 1.0)), person(at=(-3.0, -1.0))
    sut = persons_to_capsules([far1, near, far2])
    assert len(sut) <= 16
    kp = near
    find(sut, node(kp, "l_elbow"), node(kp, "l_wrist"))  # still its own forearm


def test_nobody_gives_an_empty_sample():
    assert persons_to_capsules([]).shape == (0, 7)


@pytest.mark.parametrize(
    "fmt,size", [("coco17", 17), ("mediapipe33", 33), ("kinect32", 32), ("zed34", 34), ("zed38", 38)]
)
def test_every_format_maps_to_the_same_body(fmt, size):
    f = skeleton.FORMATS[fmt]
    assert f.size == size and len(set(f.names)) == size
    assert set(f.nodes) == set(skeleton.NODES) - {"head", "neck", "pelvis"}
    sut = persons_to_capsules([person(fmt)], fmt=fmt)
    ref = persons_to_capsules([person("coco17")], fmt="coco17")
    np.testing.assert_allclose(sut, ref, atol=1e-12)


def test_the_4th_column_is_the_confidence():
    kp = person()
    conf = conf_all()
    conf[COCO.nodes["l_wrist"]] = 0.2
    four = np.concatenate([kp, conf[:, None]], axis=1)
    np.testing.assert_array_equal(persons_to_capsules([four]), persons_to_capsules([kp], [conf]))
    np.testing.assert_array_equal(persons_to_capsules(np.stack([four])), persons_to_capsules([kp], [conf]))


def test_kinect_neck_and_pelvis_keypoints_anchor_a_missing_torso():
    f = skeleton.KINECT32
    kp = person("kinect32")
    conf = np.ones(f.size)
    for n in ("l_shoulder", "r_shoulder", "l_hip", "r_hip"):
        conf[f.nodes[n]] = 0.0
    sut = persons_to_capsules([kp], [conf], fmt="kinect32")
    truth = true_parts(person("coco17"))
    assert covered(sample_capsules(truth, np.random.default_rng(3)), sut).all()
    neck = kp[f.index("neck")]
    # The torso hangs off the neck keypoint, not a 2 m cell capsule.
    assert (sut[:, 6] < 1.5).all()
    assert any(np.allclose(c[0:3], neck) or np.allclose(c[3:6], neck) for c in sut)


@pytest.mark.parametrize(
    "bad",
    [np.zeros((16, 3)), np.zeros((17, 2)), np.zeros((17,))],
    ids=["16 keypoints", "2 columns", "flat"],
)
def test_wrong_shapes_are_refused(bad):
    with pytest.raises(ValueError, match="coco17"):
        persons_to_capsules([bad])


def test_an_unknown_format_is_refused():
    with pytest.raises(ValueError, match="unknown keypoint format"):
        persons_to_capsules([person()], fmt="body25")


def test_bounding_capsule_contains_its_capsules():
    rng = np.random.default_rng(5)
    caps = true_parts(person())
    sut = skeleton.bounding_capsule(caps)
    assert covered(sample_capsules(caps, rng), sut[None]).all()

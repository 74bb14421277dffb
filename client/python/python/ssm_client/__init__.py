"""Python peer of the ssm safety service over iceoryx2 shared memory.

* :class:`Tracker` publishes human samples (capsules from a numpy array,
  stamped with the camera's capture time);
  :func:`ssm_client.skeleton.persons_to_capsules` turns skeleton keypoints
  into those capsules.
* :class:`CommandReader` reads the service's :class:`Command` s.
* :class:`RobotStatePublisher` and :class:`PathPublisher` are the outputs
  of a controller written in Python, with :class:`JointPath`,
  :class:`TimingLaw` and :class:`StopPlan` evaluated exactly as the
  service evaluates them.
* :class:`Controller` is the whole controller side (the C library's
  driver): the contract's state machine with its ports; ``set_task`` then
  ``tick()`` each period returns the setpoint.

Time: every stamp is ns of ``CLOCK_MONOTONIC`` (:func:`monotonic_ns`, the
same as ``time.monotonic_ns()`` on Linux). A human sample's stamp is the
time the camera **captured** the frame, converted to that clock, not the
time it is published: the service grows its zones by 1.6 m/s x the
sample's age, so a stamp that hides the tracker's latency hides distance
the person may have walked. Law breaks and plan times are seconds of the
same clock (``stamp_ns * 1e-9``).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from . import skeleton
from ._native import (
    CONTRACT_VERSION,
    MAX_COORDINATE,
    MAX_DOF,
    MAX_HUMAN_CAPSULES,
    MAX_HUMAN_RADIUS,
    Command,
    CommandReader,
    Controller,
    JointPath,
    PathPublisher,
    PortError,
    RobotStatePublisher,
    StopPlan,
    TimingLaw,
    monotonic_ns,
    own_stop_plan,
    restart_law,
)
from ._native import Tracker as _NativeTracker
from .skeleton import persons_to_capsules

__all__ = [
    "CONTRACT_VERSION",
    "MAX_COORDINATE",
    "MAX_DOF",
    "MAX_HUMAN_CAPSULES",
    "MAX_HUMAN_RADIUS",
    "Command",
    "CommandReader",
    "Controller",
    "JointPath",
    "PathPublisher",
    "PortError",
    "RobotStatePublisher",
    "StopPlan",
    "TimingLaw",
    "Tracker",
    "capture_to_monotonic_ns",
    "monotonic_ns",
    "own_stop_plan",
    "persons_to_capsules",
    "restart_law",
    "skeleton",
]


def _first_non_real(obj, where: str = ""):
    """The index and type name of the first bool or complex number in a
    nested list/tuple/array (numpy would turn True into 1.0 and drop an
    imaginary part), else None."""
    if isinstance(obj, (bool, np.bool_, complex, np.complexfloating)):
        return where, type(obj).__name__
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "bc":
            first = np.argwhere(np.ones(obj.shape, dtype=bool))
            index = "".join(f"[{i}]" for i in first[0]) if len(first) else ""
            return where + index, obj.dtype.name
        if obj.dtype.kind != "O":
            return None
    if isinstance(obj, (list, tuple, np.ndarray)):
        for i, x in enumerate(obj):
            found = _first_non_real(x, f"{where}[{i}]")
            if found is not None:
                return found
    return None


class Tracker(_NativeTracker):
    """The human tracker's port on ``{prefix}/ssm/human``.

    ``Tracker(prefix="")`` opens it (raises :class:`PortError`);
    ``publish(capsules, stamp_ns)`` sends one sample and returns its
    ``seq`` (1, 2, ...). ``capsules`` is array-like ``(n, 7)``
    ``[ax, ay, az, bx, by, bz, radius]`` (m, robot base frame), ``n <= 16``;
    ``stamp_ns`` the capture time in ns of ``CLOCK_MONOTONIC``. A bad
    sample raises ``ValueError`` and nothing is sent. ``n = 0`` means
    "nobody seen"; a tracker that cannot see must stop publishing instead
    (the service then stops the robot for stale input).
    """

    def publish(self, capsules, stamp_ns: int) -> int:  # type: ignore[override]
        if isinstance(stamp_ns, (bool, np.bool_)) or not isinstance(stamp_ns, (int, np.integer)):
            raise TypeError(
                f"stamp_ns must be an int (the capture time in ns of CLOCK_MONOTONIC), "
                f"not {type(stamp_ns).__name__}"
            )
        if isinstance(capsules, (dict, str, bytes)):
            raise TypeError(
                "capsules must be array-like (n, 7) rows [ax, ay, az, bx, by, bz, radius], "
                f"not {type(capsules).__name__}"
            )
        bad = _first_non_real(capsules)
        if bad is not None:
            where, name = bad
            raise TypeError(f"capsules{where} is a {name}: give a real number (m)")
        raw = np.asarray(capsules)
        if raw.dtype.kind not in "iuf" and raw.dtype.kind != "O":
            raise TypeError(
                f"capsules of dtype {raw.dtype}: rows of real numbers (m) expected"
            )
        try:
            a = raw.astype(np.float64)
        except (TypeError, ValueError) as e:
            raise TypeError(f"capsules: rows of real numbers (m) expected ({e})") from None
        if a.size == 0:
            a = a.reshape(0, 7)
        if a.ndim != 2 or a.shape[1] != 7:
            raise ValueError(
                f"capsules of shape {a.shape}; (n, 7) rows [ax, ay, az, bx, by, bz, radius] expected"
            )
        return super().publish(a.tolist(), int(stamp_ns))


def capture_to_monotonic_ns(capture_ns: int, capture_clock_now_ns: int, now_ns: Optional[int] = None) -> int:
    """A capture time on another clock (a camera's, or ``time.time_ns()``)
    as ns of ``CLOCK_MONOTONIC``: ``capture_ns`` shifted by the offset
    between the two clocks read now (``capture_clock_now_ns`` on the other
    clock, ``now_ns`` on ``CLOCK_MONOTONIC``, default :func:`monotonic_ns`).
    """
    now = monotonic_ns() if now_ns is None else int(now_ns)
    return now - (int(capture_clock_now_ns) - int(capture_ns))

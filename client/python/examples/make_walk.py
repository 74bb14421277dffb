#!/usr/bin/env python3
"""Write walk_coco17.jsonl: one person walking past the robot, COCO-17.

The person walks along y from -2 m to +2 m at x = 0.9 m (0.5 m/s, 8 s,
15 frames/s), arms swinging; the left wrist's confidence dips below 0.5
for one second (occluded), and for the last 0.4 s only the ankles are
seen (leaving the view). Deterministic: run it again to regenerate the
committed file.

Format (JSON lines), one frame per line:
    {"t": <s since the first frame>, "format": "coco17",
     "people": [[[x, y, z, confidence], ... K keypoints], ... people]}
metres in the robot base frame (z up), confidence in [0, 1].
"""

import json
import math
import pathlib

RATE = 15.0
DURATION = 8.0
X = 0.9


def frame(t: float):
    y = -2.0 + 0.5 * t
    s = math.sin(2 * math.pi * 0.9 * t)  # gait phase
    sway = 0.15 * s

    def p(dx, dy, z, c=0.95):
        return [round(X + dx, 4), round(y + dy, 4), round(z, 4), c]

    kp = [
        p(0.09, 0.0, 1.66),  # nose
        p(0.07, 0.03, 1.69), p(0.07, -0.03, 1.69),  # eyes
        p(-0.01, 0.075, 1.66), p(-0.01, -0.075, 1.66),  # ears
        p(0.0, 0.19, 1.45), p(0.0, -0.19, 1.45),  # shoulders
        p(sway, 0.21, 1.16), p(-sway, -0.21, 1.16),  # elbows
        p(2 * sway + 0.05, 0.21, 0.9), p(-2 * sway + 0.05, -0.21, 0.9),  # wrists
        p(0.0, 0.1, 0.95), p(0.0, -0.1, 0.95),  # hips
        p(-sway, 0.1, 0.5), p(sway, -0.1, 0.5),  # knees
        p(-2 * sway, 0.1, 0.08), p(2 * sway, -0.1, 0.08),  # ankles
    ]  # fmt: skip
    if 3.0 <= t < 4.0:
        kp[9][3] = 0.2  # left wrist occluded
    if t >= DURATION - 0.4:
        for i in range(15):
            kp[i][3] = 0.0  # only the ankles are seen
    return {"t": round(t, 6), "format": "coco17", "people": [kp]}


def main():
    out = pathlib.Path(__file__).with_name("walk_coco17.jsonl")
    n = int(DURATION * RATE)
    with out.open("w") as f:
        for k in range(n):
            f.write(json.dumps(frame(k / RATE), separators=(",", ":")) + "\n")
    print(f"{out}: {n} frames")


if __name__ == "__main__":
    main()

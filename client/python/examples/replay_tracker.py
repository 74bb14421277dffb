#!/usr/bin/env python3
"""Replay a keypoint file into the ssm service as a human tracker.

    python replay_tracker.py walk_coco17.jsonl --prefix P [--latency 0.05]

Each frame (JSON lines, see make_walk.py: {"t", "format", "people"}) is
turned into capsules with ssm_client.skeleton.persons_to_capsules and
published at the file's rate. The stamp is the frame's capture time on
CLOCK_MONOTONIC: a real camera pipeline stamps the capture instant; a
replay pretends the frame was captured `--latency` s before it is
published (monotonic_ns() at publish minus the latency). The commands the
service answers are printed once per second.
"""

import argparse
import json
import time

import ssm_client as ssm
from ssm_client.skeleton import persons_to_capsules


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("file")
    ap.add_argument("--prefix", default="", help="service-name prefix (as ssm serve --prefix)")
    ap.add_argument("--latency", type=float, default=0.05, help="capture-to-publish latency, s")
    ap.add_argument("--threshold", type=float, default=0.5, help="keypoint confidence threshold")
    ap.add_argument("--no-legs", action="store_true", help="publish no thigh and shank capsules")
    ap.add_argument("--loop", action="store_true", help="replay the file again and again")
    args = ap.parse_args()
    with open(args.file) as f:
        frames = [json.loads(line) for line in f if line.strip()]
    tracker = ssm.Tracker(args.prefix)
    reader = ssm.CommandReader(args.prefix)
    latency_ns = int(args.latency * 1e9)
    last_print = 0.0
    while True:
        start = time.monotonic() - frames[0]["t"]
        for fr in frames:
            delay = start + fr["t"] - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            people = fr["people"]
            caps = persons_to_capsules(
                people, fmt=fr.get("format", "coco17"), threshold=args.threshold, legs=not args.no_legs
            )
            seq = tracker.publish(caps, ssm.monotonic_ns() - latency_ns)
            cmd = reader.latest()
            if time.monotonic() - last_print >= 1.0:
                last_print = time.monotonic()
                print(f"t={fr['t']:5.2f} s  sample {seq}: {len(caps)} capsules  command: {cmd}", flush=True)
        if not args.loop:
            break


if __name__ == "__main__":
    main()

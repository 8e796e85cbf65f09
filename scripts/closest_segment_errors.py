#!/usr/bin/env python3
"""The keypoint error in the one direction that moves the distance: for every claimed frame of a
monitor run (evidence_complete, with u_d), the closest human segment, the direction n from the
robot's closest point to the human's, and the error along n of the segment's point (interpolated
between its two keypoints, against the recording's ground truth), divided by the standard
deviation along n that the keypoints' covariances give. Its standard deviation is 1 when the
covariances are right in that direction, below 1 when they are too large. Printed with Type A
alone (`cov`) and Type A + B (`cov_combined`, where present), overall and per closest segment.
BODY_25 only. Standard library only. docs/validation.md.

usage: scripts/closest_segment_errors.py RECORDING MONITOR.jsonl KEYPOINTS.jsonl
       (KEYPOINTS.jsonl from `sepmon keypoints RECORDING -c CONFIG`, the monitor's configuration)"""
import csv
import json
import math
import statistics
import sys

SEGMENTS = {  # geometry/skeleton_definitions.cpp, BODY_25
    "spine": ("Neck", "MidHip"), "right_collarbone": ("Neck", "RShoulder"),
    "left_collarbone": ("Neck", "LShoulder"), "right_upper_arm": ("RShoulder", "RElbow"),
    "right_forearm": ("RElbow", "RWrist"), "right_hand": ("RElbow", "RWrist"),
    "left_upper_arm": ("LShoulder", "LElbow"), "left_forearm": ("LElbow", "LWrist"),
    "left_hand": ("LElbow", "LWrist"), "right_hip": ("MidHip", "RHip"),
    "left_hip": ("MidHip", "LHip"), "right_thigh": ("RHip", "RKnee"),
    "right_shank": ("RKnee", "RAnkle"), "right_foot": ("RHeel", "RBigToe"),
    "left_thigh": ("LHip", "LKnee"), "left_shank": ("LKnee", "LAnkle"),
    "left_foot": ("LHeel", "LBigToe"), "right_flank": ("RShoulder", "RHip"),
    "left_flank": ("LShoulder", "LHip"), "neck": ("Neck", "Nose"), "head": ("REar", "LEar"),
}


def sub(a, b):
    return [x - y for x, y in zip(a, b)]


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def quad(n, c):
    return sum(n[i] * c[i][j] * n[j] for i in range(3) for j in range(3))


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    rec, monitor, keypoints = sys.argv[1:]
    truth = {}
    with open(rec + "/groundtruth/keypoints.csv") as f:
        for r in csv.DictReader(f):
            truth[(int(r["frame"]), r["name"])] = [float(r[c]) for c in "xyz"]
    kps = {}
    with open(keypoints) as f:
        for line in f:
            r = json.loads(line)
            kps[r["frame"]] = {k["name"]: k for k in r["keypoints"]}
    rows = []  # (segment, z with A, z with A + B)
    with open(monitor) as f:
        for line in f:
            r = json.loads(line)
            if not r.get("evidence_complete") or "closest" not in r or r.get("u_d") is None:
                continue
            frame, c = r["frame"], r["closest"]
            if c["segment"] not in SEGMENTS or frame not in kps:
                continue
            a, b = SEGMENTS[c["segment"]]
            ka, kb = kps[frame].get(a), kps[frame].get(b)
            if not ka or not kb or not ka["valid"] or not kb["valid"]:
                continue
            pa, pb, ph, pr = ka["p"], kb["p"], c["p_human"], c["p_robot"]
            ab = sub(pb, pa)
            t = min(1.0, max(0.0, dot(sub(ph, pa), ab) / dot(ab, ab)))
            d = sub(ph, pr)
            n = [x / math.sqrt(dot(d, d)) for x in d]
            ea, eb = sub(pa, truth[(frame, a)]), sub(pb, truth[(frame, b)])
            e = dot(n, [(1 - t) * x + t * y for x, y in zip(ea, eb)])
            z = []
            for key in ("cov", "cov_combined"):
                ca, cb = ka.get(key, ka["cov"]), kb.get(key, kb["cov"])
                z.append(e / math.sqrt((1 - t) ** 2 * quad(n, ca) + t ** 2 * quad(n, cb)))
            rows.append((c["segment"], z[0], z[1]))
    if not rows:
        sys.exit("no claimed frame with a closest segment")

    def sd(values):
        return math.sqrt(statistics.mean(v * v for v in values))

    print("| closest segment | frames | sd of z, Type A | sd of z, A + B |")
    print("|---|---|---|---|")
    print(f"| all | {len(rows)} | {sd([r[1] for r in rows]):.2f} | {sd([r[2] for r in rows]):.2f} |")
    for seg in sorted({r[0] for r in rows}):
        group = [r for r in rows if r[0] == seg]
        print(f"| {seg} | {len(group)} | {sd([r[1] for r in group]):.2f} | "
              f"{sd([r[2] for r in group]):.2f} |")


main()

#!/usr/bin/env python3
"""Keypoint errors of `sepmon keypoints` output against a simulated recording's ground truth
(groundtruth/keypoints.csv): MPJPE, errors > 10 cm, coverage of the 95 % ellipsoid of the Type A
covariance and the mean normalised squared error (3 when honest), over every valid keypoint and
per source (fused, triangulated, constrained, lifted, ...). Standard library only.

usage: scripts/keypoint_errors.py RECORDING KEYPOINTS.jsonl"""
import csv
import json
import math
import statistics
import sys

CHI2_3_95 = 7.814727903251178


def solve3(a, b):
    """x with a x = b for a 3x3 matrix (Cramer's rule)."""
    def det(m):
        return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
    d = det(a)
    out = []
    for i in range(3):
        m = [row[:] for row in a]
        for r in range(3):
            m[r][i] = b[r]
        out.append(det(m) / d)
    return out


def summary(name, rows):
    errs = [e for e, _ in rows]
    nses = [n for _, n in rows]
    inside = sum(n <= CHI2_3_95 for n in nses) / len(rows)
    print(f"| {name} | {len(rows)} | {1e3 * statistics.mean(errs):.1f} "
          f"({1e3 * statistics.median(errs):.1f}) | {sum(e > 0.1 for e in errs)} | "
          f"{inside:.3f} | {statistics.mean(nses):.1f} |")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    rec, out = sys.argv[1], sys.argv[2]
    truth = {}
    with open(rec + "/groundtruth/keypoints.csv") as f:
        for r in csv.DictReader(f):
            truth[(int(r["frame"]), int(r["keypoint"]))] = [float(r[c]) for c in "xyz"]
    rows, by_source = [], {}
    with open(out) as f:
        for line in f:
            j = json.loads(line)
            for k, kp in enumerate(j["keypoints"]):
                if not kp["valid"]:
                    continue
                e = [a - b for a, b in zip(kp["p"], truth[(j["frame"], k)])]
                row = (math.sqrt(sum(v * v for v in e)),
                       sum(a * b for a, b in zip(e, solve3(kp["cov"], e))))
                rows.append(row)
                by_source.setdefault(kp["source"], []).append(row)
    if not rows:
        sys.exit("no valid keypoint")
    print("| keypoints | n | MPJPE mm (median) | > 10 cm | 95 % coverage | mean NSE |")
    print("|---|---|---|---|---|---|")
    summary("all", rows)
    for source in sorted(by_source):
        summary(source, by_source[source])


main()

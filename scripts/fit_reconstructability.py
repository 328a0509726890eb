#!/usr/bin/env python3
"""Fits predicted recall's per-photo success model to measured stereo.

Input: the table bench_stereo_success writes (one row per rendered
configuration: a reference photo, two sources at +-theta, a surface material,
incidence and distance; `share` = the reference's pixels whose MVS depth
lands within tau of the true surface). Output: the constants of
planner::ReconstructabilityOptions, whose per-photo success is

    q = success_frontal * window(theta) * ramp(incidence) * ramp(distance)

  window    1 where the triangulation angle to the partners is inside
            [min_angle_deg, max_angle_deg], else 0: the swept angles whose mean
            share (over materials) is at least half the plateau;
  plateau   the median share of the angles at or above half the best one;
  baseline  a partner counts only while the baseline tilts at most
            max_baseline_tilt_deg from across the reference's look toward
            it: the largest swept tilt whose mean share is at least half the
            baseline sweep's plateau (same rule as the angle window);
  incidence linear in cos(incidence) from 1 at incidence_full_deg to 0 at
            incidence_zero_deg; success_frontal, full and zero by least
            squares on the incidence sweep (1-degree grid);
  distance  1 up to distance_full_gsd_ratio x the nominal distance (where the
            ground sampling distance is tau / 3), then linear to 0 at twice
            that; the ratio by least squares on the distance sweep (0.05 grid),
            with the success and incidence terms above held.

    scripts/fit_reconstructability.py TABLE.csv [--out FIT.json]
    scripts/fit_reconstructability.py TABLE.csv --check FIT.json

--check recomputes the fit and exits 1 when it differs from FIT.json.
"""
import argparse
import csv
import json
import math
import os
import statistics
import sys
from collections import defaultdict


def mean_by(rows, key):
    groups = defaultdict(list)
    for r in rows:
        groups[r[key]].append(r["share"])
    return {k: statistics.fmean(v) for k, v in sorted(groups.items())}


def incidence_ramp(inc_deg, full_deg, zero_deg):
    c, cf, cz = (math.cos(math.radians(x)) for x in (inc_deg, full_deg, zero_deg))
    return min(1.0, max(0.0, (c - cz) / (cf - cz)))


def distance_ramp(ratio, full_ratio):
    return min(1.0, max(0.0, 2 - ratio / full_ratio))


def fit(rows):
    for r in rows:
        for k in ("theta_deg", "incidence_deg", "distance_m", "baseline_deg", "gsd_m", "tau_m", "share"):
            r[k] = float(r[k])
    taus = {r["tau_m"] for r in rows}
    if len(taus) != 1:
        raise SystemExit("fit_reconstructability: the table mixes tolerances %s; fit one at a time" % sorted(taus))
    tau = taus.pop()
    angle_rows = [r for r in rows if r["sweep"] == "angle"]
    inc_rows = [r for r in rows if r["sweep"] == "incidence"]
    dist_rows = [r for r in rows if r["sweep"] == "distance"]
    base_rows = [r for r in rows if r["sweep"] == "baseline"]
    if not angle_rows or not inc_rows or not dist_rows or not base_rows:
        raise SystemExit("fit_reconstructability: the table needs angle, incidence, distance and baseline sweeps")
    # Nominal distance: where GSD = tau / 3 (distance / GSD is the focal length in pixels).
    fx = angle_rows[0]["distance_m"] / angle_rows[0]["gsd_m"]
    nominal_m = tau / 3 * fx

    by_angle = mean_by(angle_rows, "theta_deg")
    best = max(by_angle.values())
    plateau = statistics.median(v for v in by_angle.values() if v >= best / 2)
    inside = [a for a, v in by_angle.items() if v >= plateau / 2]
    min_angle, max_angle = min(inside), max(inside)

    by_tilt = mean_by(base_rows, "baseline_deg")
    best_tilt = max(by_tilt.values())
    tilt_plateau = statistics.median(v for v in by_tilt.values() if v >= best_tilt / 2)
    max_tilt = max(t for t, v in by_tilt.items() if v >= tilt_plateau / 2)

    by_inc = mean_by(inc_rows, "incidence_deg")
    best_fit = None
    for full in range(0, 90):
        for zero in range(full + 1, 91):
            ramp = [incidence_ramp(i, full, zero) for i in by_inc]
            denom = sum(x * x for x in ramp)
            if denom == 0:
                continue
            s = min(1.0, sum(x * v for x, v in zip(ramp, by_inc.values())) / denom)
            err = sum((s * x - v) ** 2 for x, v in zip(ramp, by_inc.values()))
            if best_fit is None or err < best_fit[0] - 1e-12:
                best_fit = (err, s, full, zero)
    _, success, inc_full, inc_zero = best_fit

    by_dist = mean_by(dist_rows, "distance_m")
    # The distance sweep's incidence (one value) scales its success.
    dist_inc = dist_rows[0]["incidence_deg"]
    base = success * incidence_ramp(dist_inc, inc_full, inc_zero)
    # The nominal distance itself is in the angle sweep at the same incidence.
    points = {d / nominal_m: v for d, v in by_dist.items()}
    points.update({1.0: by_angle.get(dist_rows[0]["theta_deg"], base)})
    best_d = None
    for k in range(10, 81):
        full_ratio = k * 0.05
        err = sum((base * distance_ramp(x, full_ratio) - v) ** 2 for x, v in points.items())
        if best_d is None or err < best_d[0] - 1e-12:
            best_d = (err, full_ratio)
    full_ratio = best_d[1]

    return {
        "tau_m": tau,
        "nominal_distance_m": round(nominal_m, 2),
        "min_angle_deg": min_angle,
        "max_angle_deg": max_angle,
        "max_baseline_tilt_deg": max_tilt,
        "success_frontal": round(success, 3),
        "incidence_full_deg": float(inc_full),
        "incidence_zero_deg": float(inc_zero),
        "distance_full_gsd_ratio": round(full_ratio, 2),
        "measured": {
            "angle_deg": {str(k): round(v, 4) for k, v in by_angle.items()},
            "incidence_deg": {str(k): round(v, 4) for k, v in by_inc.items()},
            "baseline_tilt_deg": {str(k): round(v, 4) for k, v in by_tilt.items()},
            "distance_ratio": {str(round(k, 3)): round(v, 4) for k, v in sorted(points.items())},
        },
        "fitted": {
            "incidence_deg": {str(i): round(success * incidence_ramp(i, inc_full, inc_zero), 4) for i in by_inc},
            "distance_ratio": {str(round(k, 3)): round(base * distance_ramp(k, full_ratio), 4)
                               for k in sorted(points)},
        },
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("table")
    parser.add_argument("--out")
    parser.add_argument("--check")
    args = parser.parse_args()
    try:
        with open(args.table, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise SystemExit("fit_reconstructability: cannot read %s: %s" % (args.table, e.strerror))
    result = fit(rows)
    text = json.dumps(result, indent=2) + "\n"
    if args.check:
        with open(args.check) as f:
            committed = json.load(f)
        if committed != json.loads(text):
            print("fit_reconstructability: %s differs from the fit of %s; rerun with --out" % (args.check, args.table))
            return 1
        print("fit_reconstructability: %s reproduces %s" % (args.table, args.check))
        return 0
    if args.out:
        tmp = args.out + ".tmp"
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, args.out)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

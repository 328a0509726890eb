#!/usr/bin/env python3
"""Calibrates the predicted-recall model against flown and reconstructed plans.

For every demo folder given (each holds coarse/coarse.ply, the three plans and
report/summary.json with the achieved recall at tau = 3 x GSD), runs
`aeroscan predict` over a grid of model constants and prints the setting whose
predictions fall closest to the achieved recall (the largest error first,
then the mean), with every run's prediction beside its measurement.

    scripts/calibrate_prediction.py [--aeroscan build/apps/aeroscan] DEMO_DIR...
"""
import argparse
import itertools
import json
import os
import subprocess
import sys
import tempfile


def achieved(run):
    with open(os.path.join(run, "report", "summary.json")) as f:
        summary = json.load(f)
    tau = summary["headline_tau_m"]
    out = {}
    for s in summary["strategies"]:
        if s["status"] != "ok":
            continue
        best = min(s["metrics"], key=lambda m: abs(m["tau_m"] - tau))
        out[s["name"]] = best["recall"]
    return out


def predict(aeroscan, run, names, setting, samples):
    with tempfile.NamedTemporaryFile(suffix=".json") as tmp:
        cmd = [aeroscan, "predict", "--mesh", os.path.join(run, "coarse", "coarse.ply"), "--samples", str(samples),
               "--json", tmp.name]
        for n in names:
            cmd += ["--plan", os.path.join(run, n, "plan.json")]
        for k, v in setting.items():
            cmd += ["--" + k, str(v)]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(tmp.name) as f:
            return [e["predicted_recall"] for e in json.load(f)]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--aeroscan", default="build/apps/aeroscan")
    parser.add_argument("--samples", type=int, default=6000)
    parser.add_argument("runs", nargs="+")
    args = parser.parse_args()
    data = [(run, achieved(run)) for run in args.runs]
    grid = {
        "success": [0.6, 0.7, 0.8],
        "max-angle": [20, 25, 30],
        "distance-full": [100, 150, 250],
        "min-views": [2, 3],
    }
    results = []
    for values in itertools.product(*grid.values()):
        setting = dict(zip(grid.keys(), values))
        errors, rows = [], []
        for run, measured in data:
            names = sorted(measured)
            for name, p in zip(names, predict(args.aeroscan, run, names, setting, args.samples)):
                errors.append(p - measured[name])
                rows.append((run, name, p, measured[name]))
        worst = max(abs(e) for e in errors)
        mean = sum(abs(e) for e in errors) / len(errors)
        results.append((worst, mean, setting, rows))
        print(f"{setting}: largest error {worst:.3f}, mean {mean:.3f}", file=sys.stderr)
    results.sort(key=lambda r: (r[0], r[1]))
    worst, mean, setting, rows = results[0]
    print(f"best: {json.dumps(setting)}  largest error {worst:.3f}, mean {mean:.3f}")
    for run, name, p, m in rows:
        print(f"  {run} {name}: predicted {p:.3f}, achieved {m:.3f}, error {p - m:+.3f}")


if __name__ == "__main__":
    main()

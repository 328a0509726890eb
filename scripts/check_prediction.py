#!/usr/bin/env python3
"""Predicted against achieved recall over flown and reconstructed plans.

For every demo folder given (each holds coarse/coarse.ply, the three plans and
report/summary.json with the achieved recall at tau = 3 x GSD), runs
`aeroscan predict` with the model's defaults (or the constants given with
--set) and prints each strategy's prediction beside its measurement, the
largest and mean error and the rank correlation. The model's defaults are
fitted to rendered stereo (scripts/fit_reconstructability.py); this checks
them against the closed loop.

With --truth it also predicts over the true scene (scene.ply): the planner
only has the coarse mesh, so the difference between the two columns is the
coarse mesh's share of the error and what is left is the model's.

    scripts/check_prediction.py [--aeroscan build/apps/aeroscan] [--set success=0.8 ...] [--truth] DEMO_DIR...
"""
import argparse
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
    return out, tau


def predict(aeroscan, run, names, setting, samples, tau, mesh=os.path.join("coarse", "coarse.ply")):
    with tempfile.NamedTemporaryFile(suffix=".json") as tmp:
        cmd = [aeroscan, "predict", "--mesh", os.path.join(run, mesh), "--samples", str(samples),
               "--json", tmp.name]
        if tau:
            cmd += ["--tolerance", str(tau)]
        for n in names:
            cmd += ["--plan", os.path.join(run, n, "plan.json")]
        for k, v in setting.items():
            cmd += ["--" + k, str(v)]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(tmp.name) as f:
            return [e["predicted_recall"] for e in json.load(f)]


def ranks(values):
    order = sorted(range(len(values)), key=lambda i: values[i])
    r = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2
        i = j + 1
    return r


def spearman(a, b):
    ra, rb = ranks(a), ranks(b)
    n = len(a)
    ma, mb = sum(ra) / n, sum(rb) / n
    cov = sum((x - ma) * (y - mb) for x, y in zip(ra, rb))
    va = sum((x - ma) ** 2 for x in ra) ** 0.5
    vb = sum((y - mb) ** 2 for y in rb) ** 0.5
    return cov / (va * vb) if va > 0 and vb > 0 else 0.0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--aeroscan", default="build/apps/aeroscan")
    parser.add_argument("--samples", type=int, default=20000)
    parser.add_argument("--set", action="append", default=[], help="predict option=value, e.g. success=0.8")
    parser.add_argument("--headline-tau", action="store_true",
                        help="pass each run's headline tau (else the model's own: 3 x the plans' mean GSD)")
    parser.add_argument("--truth", action="store_true",
                        help="also predict over the true scene (scene.ply), to separate the coarse mesh's error")
    parser.add_argument("runs", nargs="+")
    args = parser.parse_args()
    setting = dict(s.split("=", 1) for s in args.set)
    predicted, measured, on_truth = [], [], []
    for run in args.runs:
        got, tau = achieved(run)
        names = sorted(got)
        run_tau = tau if args.headline_tau else 0
        coarse = predict(args.aeroscan, run, names, setting, args.samples, run_tau)
        truth = (predict(args.aeroscan, run, names, setting, args.samples, run_tau, "scene.ply")
                 if args.truth else [None] * len(names))
        for name, p, t in zip(names, coarse, truth):
            predicted.append(p)
            measured.append(got[name])
            line = f"{run} {name}: predicted {p:.3f}, achieved {got[name]:.3f}, error {p - got[name]:+.3f}"
            if t is not None:
                on_truth.append(t)
                line += f"; over the true scene {t:.3f}, error {t - got[name]:+.3f}"
            print(line)
    errors = [abs(p - m) for p, m in zip(predicted, measured)]
    print(f"{len(errors)} plans: largest error {max(errors):.3f}, mean {sum(errors) / len(errors):.3f}, "
          f"rank correlation {spearman(predicted, measured):.3f}")
    if on_truth:
        errors = [abs(p - m) for p, m in zip(on_truth, measured)]
        print(f"over the true scene: largest error {max(errors):.3f}, mean {sum(errors) / len(errors):.3f}, "
              f"rank correlation {spearman(on_truth, measured):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""Segmentation of the nuclei phantoms over several seeds (issue 5's count target at SNR 5), from
the repository root after `ninja -C build voxx-bench-cmap`:

  /usr/bin/python3 Documentation/benchmarks/cmap/run_touching_seeds.py [--seeds 1,...,10] [--snr 5]
      [--tuned 1,2,3,4,5]

For each seed: `voxx-bench-cmap segment --touching 0|1 --split 1 --seed S --snr 5 --threshold 400
--diagnose` (256x256x64, 40 nuclei, one process each); objects, matched nuclei, mean object Dice,
the splits, and the pairs of nuclei left in one region (the program's --diagnose lines) into
touching_seeds.json and touching_seeds.md beside this script. --tuned names the seeds that
SplitTouching's settings were chosen on (its two-ellipsoid ratio 0.6 and fill 0.99, 2026-12-24);
the summary gives them and the others (held out) apart.
"""
import argparse
import json
import os
import platform
import subprocess
import sys
import time

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.dirname(os.path.dirname(os.path.dirname(here)))
ap = argparse.ArgumentParser()
ap.add_argument("--seeds", default="1,2,3,4,5,6,7,8,9,10")
ap.add_argument("--tuned", default="1,2,3,4,5")
ap.add_argument("--snr", default="5")
ap.add_argument("--bench", default=os.path.join(root, "build", "bin", "voxx-bench-cmap"))
a = ap.parse_args()
rows = []
for touching in (0, 1):
    for seed in [int(s) for s in a.seeds.split(",")]:
        cmd = [a.bench, "segment", "--touching", str(touching), "--split", "1", "--seed", str(seed),
               "--snr", a.snr, "--threshold", "400", "--diagnose"]
        p = subprocess.run(cmd, capture_output=True, text=True, check=True)
        r = json.loads(p.stdout)
        r["seed"] = seed
        r["merged_pairs"] = [l[len("merged: "):] for l in p.stderr.splitlines() if l.startswith("merged: ")]
        rows.append(r)
        print("touching %d seed %d: %d objects, %d matched of %d" % (touching, seed, r["objects"], r["matched"], r["nuclei"]))
doc = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "machine": platform.node(),
       "cpu_count": os.cpu_count(), "command": " ".join([sys.argv[0]] + sys.argv[1:]), "rows": rows}
with open(os.path.join(here, "touching_seeds.json"), "w") as f:
    json.dump(doc, f, indent=1)
lines = ["# Nuclei phantoms over seeds (SplitTouching on)", "",
         "%s on %s (%d CPUs), `%s`: 256x256x64, 40 nuclei, SNR %s, Gaussian 1 voxel, threshold 400, "
         "minimum region 100." % (doc["date"], doc["machine"], doc["cpu_count"], doc["command"], a.snr), "",
         "| nuclei | seed | objects | count error | matched | mean object Dice | splits (examined, by cores, pieces, by ellipsoids) |",
         "|---|---:|---:|---:|---:|---:|---|"]
for r in rows:
    lines.append("| %s | %d | %d | %.1f %% | %d | %.3f | %s |" % (
        "touching" if r["touching"] else "separate", r["seed"], r["objects"], 100 * r["count_error"],
        r["matched"], r["mean_object_dice"], ", ".join(str(v) for v in r["splits"])))
tuned = set(int(x) for x in a.tuned.split(",") if x)
for t in (False, True):
    for name, group in (("all seeds", None), ("seeds the settings were chosen on", True),
                        ("held-out seeds", False)):
        sel = [r for r in rows if r["touching"] == t and (group is None or (r["seed"] in tuned) == group)]
        if not sel:
            continue
        lines.append("")
        lines.append("%s, %s (%s): mean count error %.1f %%, largest %.1f %%, matched %d of %d." % (
            "Touching" if t else "Separate", name, ", ".join(str(r["seed"]) for r in sel),
            100 * sum(r["count_error"] for r in sel) / len(sel), 100 * max(r["count_error"] for r in sel),
            sum(r["matched"] for r in sel), sum(r["nuclei"] for r in sel)))
lines += ["", "Nuclei left in one region (touching phantoms):", ""]
for r in rows:
    for m in r["merged_pairs"]:
        lines.append("- seed %d: %s" % (r["seed"], m))
with open(os.path.join(here, "touching_seeds.md"), "w") as f:
    f.write("\n".join(lines) + "\n")

#!/usr/bin/python3
"""Minimal combinatorial map benchmark (issue 5): the map core of Filters/Core/CMap beside
scipy.ndimage.label on the same label volumes, and a nuclei-phantom segmentation sweep.

The full benchmark (the default; about 6-10 minutes on a quiet 2-core machine), from the
repository root, after `ninja -C build voxx-bench-cmap`:

  /usr/bin/python3 Documentation/benchmarks/cmap/run_cmap_benchmark.py

Label volumes: N^3 uint16 (N = 128, 256, 512) of three scenes: `few` (8 nested and overlapping
ellipsoids), `voronoi1000` (Voronoi cells of 1000 jittered-grid seeds), `noise` (a uniform random
label in 0..3 per voxel). Each case is one fresh process of `voxx-bench-cmap labels` (volume made
in the process; label_regions (for the comparison with scipy), intervoxel_matrix_of_labels with
1 thread and with all cores, MinimalMap::build_from_labels, region_topology (the way from the
labels to the map: no region image), each timed --repeats times, median; darts at levels 0-3,
cells, regions, peak memory per stage; a map over the dart limit is refused and reported). The
program writes its labels to a raw file; then a fresh `/usr/bin/python3` process times scipy on
exactly those labels:
  scipy all labels  the same partition as label_regions: find_objects on labels + 1 (a bounding
                    box per label value), then ndimage.label(box == value) per value (default
                    structure: 6-connectivity), the component counts summed; the total is checked
                    against our region count;
  scipy one mask    one ndimage.label(labels != 0) on the whole volume (a single binary pass, the
                    usual connected-component benchmark; a lower bound, not the same partition).
Segmentation: `voxx-bench-cmap segment` on a 1-channel NucleiPhantom 256x256x64 with 40 nuclei
(allowTouching false and true), Gaussian sigma 1 voxel, segment_by_intensity with minimum region
size 100: against the SNR (threshold 400) and against the threshold (SNR 5).

Results beside this script (or in --out-dir): cmap_benchmark.json, cmap_benchmark.md,
cmap_time.png, cmap_throughput.png, cmap_darts.png, cmap_segmentation.png. Each file is written
to a temporary name and renamed into place.

Usage:
  /usr/bin/python3 run_cmap_benchmark.py [path/to/voxx-bench-cmap] [--sizes 128,256,512]
      [--scenes few,voronoi1000,noise] [--repeats 3] [--snrs 2,3,5,8,12,20,inf]
      [--thresholds 100,200,300,400,500,600,700] [--seg-threshold 400] [--seg-snr 5]
      [--seg-dims 256,256,64] [--seg-nuclei 40] [--no-scipy] [--quick] [--out-dir DIR]
  /usr/bin/python3 run_cmap_benchmark.py --replot [--out-dir DIR]  (charts and report from the JSON)
--quick: sizes 64,128, one repeat, SNR 3,5,10, thresholds 300,400,500, phantom 128x128x48 with 12
nuclei (a smoke test; write it elsewhere with --out-dir).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from benchinfo import machine_info, replace_write, write_json, write_text  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
DEFAULT_BIN = os.path.join(ROOT, "build", "bin", "voxx-bench-cmap")
SCENES = ["few", "voronoi1000", "noise"]
SCENE_DESC = {
    "few": "8 nested/overlapping ellipsoids (10-40 regions: at fine sizes single background voxels "
           "are cut off where ellipsoid surfaces meet)",
    "voronoi1000": "Voronoi cells of 1000 jittered-grid seeds (about 1000 regions)",
    "noise": "uniform random label 0..3 per voxel",
}
# Issue 5 targets.
TARGET_MATRIX_MVOX = 200.0      # intervoxel matrix pass, M voxels/s on 2 cores
TARGET_MAP_SECONDS = 1.0        # minimal map of 256^3 with 1000 regions
TARGET_EXTRA_BPV = 2.0          # memory beyond the input, bytes per voxel
TARGET_DICE = 0.95              # segmentation at SNR >= 5
TARGET_COUNT_ERROR = 0.02

DEFAULTS = {"sizes": "128,256,512", "scenes": ",".join(SCENES), "repeats": 3,
            "snrs": "2,3,5,8,12,20,inf", "thresholds": "100,200,300,400,500,600,700",
            "seg_threshold": 400.0, "seg_snr": "5", "seg_dims": "256,256,64", "seg_nuclei": 40}
QUICK = {"sizes": "64,128", "repeats": 1, "snrs": "3,5,10", "thresholds": "300,400,500",
         "seg_dims": "128,128,48", "seg_nuclei": 12}


# ---- the scipy side (a fresh process per case: this script with --scipy-case) ----------------
def scipy_case(path, n, repeats):
    import numpy as np
    import scipy
    from scipy import ndimage

    def status_kib(field):
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
        return -1

    def reset_peak():
        try:
            with open("/proc/self/clear_refs", "w") as f:
                f.write("5")
            return True
        except OSError:
            return False

    labels = np.fromfile(path, dtype=np.uint16).reshape(n, n, n)  # z, y, x (x fastest)
    voxels = labels.size

    def all_labels():
        shifted = labels.astype(np.int32)
        shifted += 1
        objs = ndimage.find_objects(shifted)  # label value v -> objs[v]
        del shifted
        total = 0
        for v, box in enumerate(objs):
            if box is None:
                continue
            _, k = ndimage.label(labels[box] == v)
            total += k
        return total

    def one_mask():
        _, k = ndimage.label(labels != 0)
        return k

    out = {"n": n, "voxels": voxels, "scipy": scipy.__version__, "numpy": np.__version__,
           "structure": "scipy.ndimage.generate_binary_structure(3, 1) (6-connectivity, the default)"}
    for name, fn in (("all_labels", all_labels), ("one_mask", one_mask)):
        times, count, peak = [], None, None
        for r in range(repeats):
            before = status_kib("VmRSS")
            ok = reset_peak() if r == 0 else True
            t0 = time.perf_counter()
            count = fn()
            times.append(time.perf_counter() - t0)
            if r == 0:
                peak = (status_kib("VmHWM") - before) / 1024.0
        st = sorted(times)
        med = st[len(st) // 2]
        out[name] = {"seconds_median": med, "seconds_all": times, "components": int(count),
                     "peak_extra_mib": peak, "peak_valid": ok, "mvoxels_per_s": voxels / med / 1e6}
    print(json.dumps(out))


# ---- running ---------------------------------------------------------------------------------
def run_json(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit("failed (%d): %s\n%s%s" % (p.returncode, " ".join(cmd), p.stdout, p.stderr))
    return json.loads(p.stdout)


def label_case(binary, scene, n, repeats, use_scipy, tmpdir):
    # Noise maps are huge (the build alone takes a minute at 128^3): one repeat from 128^3 on.
    rep = 1 if scene == "noise" and n >= 128 else repeats
    raw = os.path.join(tmpdir, "labels_%s_%d.raw" % (scene, n))
    cmd = [binary, "labels", "--scene", scene, "--n", str(n), "--repeats", str(rep)]
    if use_scipy:
        cmd += ["--write-labels", raw]
    t0 = time.time()
    r = run_json(cmd)
    r["wall_seconds"] = time.time() - t0
    if use_scipy:
        try:
            s = run_json(["/usr/bin/python3", os.path.abspath(__file__), "--scipy-case", raw, str(n),
                          str(rep)])
        finally:
            if os.path.exists(raw):
                os.remove(raw)
        r["scipy"] = s
        r["scipy"]["count_matches"] = s["all_labels"]["components"] == r["regions"]
    return r


def seg_case(binary, a, snr, threshold, touching, split=False):
    return run_json([binary, "segment", "--dims", a.seg_dims, "--nuclei", str(a.seg_nuclei),
                     "--touching", "1" if touching else "0", "--snr", str(snr),
                     "--threshold", "%g" % threshold, "--split", "1" if split else "0"])


def fmt_snr(s):
    return "inf" if s is None else "%g" % s


# ---- charts ----------------------------------------------------------------------------------
def plot(doc, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = doc["labels"]
    scenes = [s for s in SCENES if any(r["scene"] == s for r in res)]
    series = [  # (label, getter, style)
        ("label_regions", lambda r: r["stages"]["label_regions"]["seconds_median"], "-o"),
        ("matrix, 1 thread", lambda r: r["stages"]["matrix_threads1"]["seconds_median"], "--s"),
        ("matrix, all cores", lambda r: r["stages"]["matrix_threads0"]["seconds_median"], "-s"),
        ("MinimalMap::build", lambda r: r["stages"]["build"]["seconds_median"], "-^"),
        ("region_topology", lambda r: r["stages"]["topology"]["seconds_median"] if r["map_ok"] else None, "-v"),
        ("ours: labels to map (matrix + build)", lambda r: total_map_seconds(r), "-D"),
        ("scipy.ndimage.label, all labels", lambda r: r.get("scipy", {}).get("all_labels", {}).get("seconds_median"), ":P"),
        ("scipy.ndimage.label, one mask", lambda r: r.get("scipy", {}).get("one_mask", {}).get("seconds_median"), ":X"),
    ]
    fig, axes = plt.subplots(1, len(scenes), figsize=(5.2 * len(scenes), 4.6), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        rows = sorted((r for r in res if r["scene"] == scene), key=lambda r: r["n"])
        for label, get, style in series:
            pts = [(r["n"], get(r)) for r in rows if get(r)]
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], style, label=label, ms=5)
        for r in rows:
            if not r["map_ok"]:
                t = r["stages"]["build"]["seconds_median"]
                ax.annotate("refused\n(%.2g darts)" % r["refused_darts"], (r["n"], max(t, 1e-4)),
                            fontsize=7, color="red", xytext=(4, -18), textcoords="offset points")
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xticks([r["n"] for r in rows])
        ax.set_xticklabels(["%d³" % r["n"] for r in rows])
        ax.set_xlabel("volume")
        ax.set_ylabel("seconds (median)")
        ax.set_title(scene, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Time per stage against size (build time of a refused map = time to the refusal)",
                 fontsize=10)
    fig.tight_layout()
    replace_write(os.path.join(out_dir, "cmap_time.png"), lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)

    # Throughput: M voxels/s.
    fig, axes = plt.subplots(1, len(scenes), figsize=(5.2 * len(scenes), 4.2), squeeze=False)
    tput = [("matrix, 1 thread", lambda r: r["stages"]["matrix_threads1"].get("mvoxels_per_s"), "--s"),
            ("matrix, all cores", lambda r: r["stages"]["matrix_threads0"].get("mvoxels_per_s"), "-s"),
            ("label_regions", lambda r: r["stages"]["label_regions"].get("mvoxels_per_s"), "-o"),
            ("scipy all labels", lambda r: r.get("scipy", {}).get("all_labels", {}).get("mvoxels_per_s"), ":P"),
            ("scipy one mask", lambda r: r.get("scipy", {}).get("one_mask", {}).get("mvoxels_per_s"), ":X")]
    for ax, scene in zip(axes[0], scenes):
        rows = sorted((r for r in res if r["scene"] == scene), key=lambda r: r["n"])
        for label, get, style in tput:
            pts = [(r["n"], get(r)) for r in rows if get(r)]
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], style, label=label, ms=5)
        ax.axhline(TARGET_MATRIX_MVOX, color="red", lw=1, ls="--", label="matrix target (200 M/s)")
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xticks([r["n"] for r in rows])
        ax.set_xticklabels(["%d³" % r["n"] for r in rows])
        ax.set_ylabel("M voxels / s")
        ax.set_title(scene, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    replace_write(os.path.join(out_dir, "cmap_throughput.png"), lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)

    # Darts per level.
    fig, ax = plt.subplots(figsize=(max(6.4, 0.9 * len(res) + 2), 4.6))
    keys = sorted(res, key=lambda r: (SCENES.index(r["scene"]), r["n"]))
    width = 0.2
    colors = ["#bdbdbd", "#9ecae1", "#4292c6", "#08519c"]
    for lvl in range(4):
        xs = [i + (lvl - 1.5) * width for i in range(len(keys))]
        ys = [max(r["darts"]["level%d" % lvl], 1) for r in keys]
        bars = ax.bar(xs, ys, width, color=colors[lvl], label="level %d%s" % (lvl, " (minimal map)" if lvl == 3 else ""))
        if lvl == 3:
            for b, r in zip(bars, keys):
                if not r["map_ok"]:
                    b.set_hatch("//")
                    b.set_edgecolor("red")
                    ax.annotate("refused", (b.get_x() + width / 2, b.get_height()), ha="center",
                                va="bottom", fontsize=6, color="red")
    ax.set_yscale("log")
    ax.set_xticks(range(len(keys)))
    ax.set_xticklabels(["%s\n%d³" % (r["scene"], r["n"]) for r in keys], fontsize=7)
    ax.set_ylabel("darts")
    ax.set_title("Darts per level (levels 0-2 counted from the matrix; hatched: over the dart limit, not built)",
                 fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    replace_write(os.path.join(out_dir, "cmap_darts.png"), lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)

    # Segmentation.
    seg = doc["segmentation"]
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.6))
    for row, (key, xlab) in enumerate((("snr", "SNR (peak / noise sd at the peak)"), ("threshold", "merge threshold (grey levels)"))):
        cases = [c for c in seg if c["sweep"] == key]
        ticks = {}
        variants = [(t, sp) for sp in (False, True) for t in (False, True)
                    if any(c["touching"] == t and bool(c.get("split")) == sp for c in cases)]
        for touching, split in variants:
            color = {(False, False): "#1b9e77", (True, False): "#d95f02",
                     (False, True): "#7570b3", (True, True): "#e7298a"}[(touching, split)]
            cs = [c for c in cases if c["touching"] == touching and bool(c.get("split")) == split]
            if key == "snr":
                big = max([c["snr"] for c in cs if c["snr"] is not None] or [1]) * 2
                xs = [c["snr"] if c["snr"] is not None else big for c in cs]
            else:
                xs = [c["threshold"] for c in cs]
            order = sorted(range(len(cs)), key=lambda i: xs[i])
            xs = [xs[i] for i in order]
            cs = [cs[i] for i in order]
            for x, c in zip(xs, cs):
                ticks[x] = "noiseless" if key == "snr" and c["snr"] is None else "%g" % x
            tag = ("touching" if touching else "separate") + (", SplitTouching" if split else "")
            axes[row][0].plot(xs, [c["dice"] for c in cs], "-o", color=color, label="foreground Dice, " + tag)
            axes[row][0].plot(xs, [c["mean_object_dice"] for c in cs], "--s", color=color, label="mean object Dice, " + tag)
            axes[row][1].plot(xs, [100 * c["count_error"] for c in cs], "-o", color=color, label=tag)
            axes[row][2].plot(xs, [c["segment_seconds"] for c in cs], "-o", color=color, label="segment_by_intensity, " + tag)
            axes[row][2].plot(xs, [c["smooth_seconds"] for c in cs], ":", color=color, label="Gaussian smoothing, " + tag)
        axes[row][0].axhline(TARGET_DICE, color="red", lw=1, ls="--", label="target 0.95")
        axes[row][1].axhline(100 * TARGET_COUNT_ERROR, color="red", lw=1, ls="--", label="target 2 %")
        axes[row][0].set_ylim(0, 1.02)
        axes[row][0].set_ylabel("Dice")
        axes[row][1].set_ylabel("object count error (%)")
        axes[row][1].set_ylim(bottom=0)
        axes[row][2].set_ylabel("seconds")
        axes[row][2].set_ylim(bottom=0)
        for ax in axes[row]:
            ax.set_xlabel(xlab)
            if key == "snr":
                ax.set_xscale("log")
                ax.minorticks_off()
            ax.set_xticks(sorted(ticks))
            ax.set_xticklabels([ticks[x] for x in sorted(ticks)], fontsize=8)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
        if key == "snr":
            axes[row][0].set_title("against SNR (threshold %g; rightmost point: noiseless)"
                                   % doc["settings"]["seg_threshold"], fontsize=9)
        else:
            axes[row][0].set_title("against the threshold (SNR %s)" % doc["settings"]["seg_snr"], fontsize=9)
    fig.suptitle("Segmentation of a %s nuclei phantom (%d nuclei), Gaussian sigma 1 voxel, min region %d"
                 % (doc["settings"]["seg_dims"].replace(",", "x"), doc["settings"]["seg_nuclei"],
                    seg[0]["min_size"] if seg else 0), fontsize=10)
    fig.tight_layout()
    replace_write(os.path.join(out_dir, "cmap_segmentation.png"), lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)


# ---- report ----------------------------------------------------------------------------------
def total_map_seconds(r):
    """Label image to minimal map: matrix of the labels (all cores) + build (None if refused).
    Runs before 2026-12-15 20:30 went through label_regions and its region image first."""
    if not r["map_ok"]:
        return None
    s = r["stages"]
    if "label_regions_extra_bytes_per_voxel" not in r["memory"]:
        return (s["label_regions"]["seconds_median"] + s["matrix_threads0"]["seconds_median"] +
                s["build"]["seconds_median"])
    return s["matrix_threads0"]["seconds_median"] + s["build"]["seconds_median"]


def verdicts(doc):
    out = []
    res = doc["labels"]
    # Matrix throughput, all cores, per case.
    rows = [r for r in res if r["stages"]["matrix_threads0"].get("mvoxels_per_s")]
    if rows:
        met = [r for r in rows if r["stages"]["matrix_threads0"]["mvoxels_per_s"] >= TARGET_MATRIX_MVOX]
        best = max(rows, key=lambda r: r["stages"]["matrix_threads0"]["mvoxels_per_s"])
        worst = min(rows, key=lambda r: r["stages"]["matrix_threads0"]["mvoxels_per_s"])
        out.append("- Matrix pass >= %g M voxels/s on %s cores: **%s**: met in %d of %d cases (best %.0f M/s, %s %d^3; "
                   "worst %.1f M/s, %s %d^3)." % (
                       TARGET_MATRIX_MVOX, doc["machine"]["cores"], "met" if len(met) == len(rows) else "not met",
                       len(met), len(rows), best["stages"]["matrix_threads0"]["mvoxels_per_s"], best["scene"],
                       best["n"], worst["stages"]["matrix_threads0"]["mvoxels_per_s"], worst["scene"], worst["n"]))
    v = [r for r in res if r["scene"] == "voronoi1000" and r["n"] == 256]
    if v:
        r = v[0]
        if r["map_ok"]:
            tot = total_map_seconds(r)
            b = r["stages"]["build"]["seconds_median"]
            out.append("- Minimal map of 256^3 with %d regions under %g s: label image to map (matrix of the "
                       "labels + build) %.2f s: **%s**; MinimalMap::build_from_labels alone %.2f s: %s." % (
                           r["regions"], TARGET_MAP_SECONDS, tot, "met" if tot < TARGET_MAP_SECONDS else "not met",
                           b, "met" if b < TARGET_MAP_SECONDS else "not met"))
        else:
            out.append("- Minimal map of 256^3 with 1000 regions: **not met** (refused: %s)." % r["map_error"])
    else:
        out.append("- Minimal map of 256^3 with 1000 regions: not measured in this run.")
    rows = [r for r in res if r["memory"]["peak_valid"]]
    if rows:
        met = [r for r in rows if r["memory"]["extra_bytes_per_voxel"] <= TARGET_EXTRA_BPV]
        out.append("- Memory beyond the input <= %g bytes/voxel (labels to map and topology: matrix, build, "
                   "topology; peak RSS over the uint16 labels): "
                   "**%s**: met in %d of %d cases (%s)." % (
                       TARGET_EXTRA_BPV, "met" if len(met) == len(rows) else "not met", len(met), len(rows),
                       ", ".join("%s %d^3 %.1f" % (r["scene"], r["n"], r["memory"]["extra_bytes_per_voxel"])
                                 for r in rows)))
        big = [r for r in rows if r["n"] >= 256 and r["map_ok"]]
        if big:
            metb = [r for r in big if r["memory"]["extra_bytes_per_voxel"] <= TARGET_EXTRA_BPV]
            out.append("- The same on the maps of 256^3 and 512^3 (the 128^3 maps are large beside their "
                       "voxels, the noise maps are refused above 128^3): **%s**: met in %d of %d cases." % (
                           "met" if len(metb) == len(big) else "not met", len(metb), len(big)))
    seg = doc["segmentation"]
    hi = [c for c in seg if c["sweep"] == "snr" and (c["snr"] is None or c["snr"] >= 5)]
    for split in (False, True):
      for touching in (False, True):
        cs = [c for c in hi if c["touching"] == touching and bool(c.get("split")) == split]
        if not cs:
            continue
        ok = [c for c in cs if c["dice"] >= TARGET_DICE and c["count_error"] <= TARGET_COUNT_ERROR]
        out.append("- Segmentation at SNR >= 5 (%s nuclei%s, threshold %g): Dice >= %g and count error <= %g %%: "
                   "**%s**: met in %d of %d cases (Dice %s; count error %s)." % (
                       "touching" if touching else "separate", ", SplitTouching" if split else "",
                       doc["settings"]["seg_threshold"], TARGET_DICE,
                       100 * TARGET_COUNT_ERROR, "met" if len(ok) == len(cs) else "not met", len(ok), len(cs),
                       ", ".join("%.3f" % c["dice"] for c in cs),
                       ", ".join("%.1f %%" % (100 * c["count_error"]) for c in cs)))
    mism = [r for r in res if "scipy" in r and not r["scipy"]["count_matches"]]
    if any("scipy" in r for r in res):
        out.append("- Region counts against scipy (all labels): %s." % (
            "equal in every case" if not mism else "**differ** in " + ", ".join(
                "%s %d^3 (%d vs %d)" % (r["scene"], r["n"], r["regions"], r["scipy"]["all_labels"]["components"])
                for r in mism)))
    return out


def write_markdown(doc, path):
    m = doc["machine"]
    v = doc["versions"]
    lines = [
        "# Minimal combinatorial map benchmark (issue 5)",
        "",
        "Targets: intervoxel matrix pass >= %g M voxels/s on 2 cores; minimal map of 256^3 with 1000 regions "
        "under %g s; memory beyond the input <= %g bytes/voxel; segmentation Dice >= %g and object count "
        "error <= %g %% at SNR >= 5." % (TARGET_MATRIX_MVOX, TARGET_MAP_SECONDS, TARGET_EXTRA_BPV, TARGET_DICE,
                                         100 * TARGET_COUNT_ERROR),
        "",
        "Machine: %s, %s cores, %s GiB RAM, %s. %s. Compiler %s (NDEBUG %s); Python %s, numpy %s, scipy %s." % (
            m["cpu"], m["cores"], m["ram_gib"], m["os"], m["date"], v["compiler"], v["ndebug"],
            v.get("python", "?"), v.get("numpy", "?"), v.get("scipy", "?")),
        "",
        "Command (from the repository root, after `ninja -C build voxx-bench-cmap`):",
        "",
        "```",
        doc["command"],
        "```",
        "",
        "Total run time: %.1f minutes; load average at start %s, at end %s." % (
            doc["seconds"] / 60, " ".join(doc.get("loadavg_start", [])), " ".join(doc.get("loadavg_end", []))),
        "",
        "## Verdict (computed by the script)",
        "",
    ]
    lines += verdicts(doc)
    lines += [
        "",
        "## Method",
        "",
        "- One fresh process of `voxx-bench-cmap labels` per case: an N^3 uint16 label volume made in the process "
        "(untimed): " + "; ".join("`%s` %s" % (k, SCENE_DESC[k]) for k in SCENES) + ". In that process, on the same "
        "data: `label_regions` (6-connected components of equal labels into an int32 region image: timed for the "
        "comparison with scipy, then freed; the map does not need it), `intervoxel_matrix_of_labels` with 1 thread "
        "and with all cores (`numberOfThreads = 0`), `MinimalMap::build_from_labels` (the matrix moved in, the "
        "labels read), `region_topology` (from the map's matrix), each run %d time(s) (noise from 128^3: once), "
        "median; outputs are "
        "allocated afresh every run. Throughput = N^3 / time. Cells: `count_cells(0..3)` of the built map, once." % doc["repeats"],
        "- Darts: level 0 = 24 per voxel, levels 1-2 from the matrix (`counts()`), level 3 = the minimal map "
        "(when refused: the count the library's refusal names). `--max-darts auto`: the dart limit is the library "
        "default (2^25) or what half of the free memory holds at %g bytes per dart (the build's measured peak cost "
        "with its temporaries), whichever is smaller, so that a too-large map is refused by the library's own "
        "check instead of being killed by the kernel; the limit used is in the JSON." % v["build_bytes_per_dart"],
        "- Memory (the program maps every block of 1 MiB or more on its own, `mallopt(M_MMAP_THRESHOLD)`, so a "
        "freed block leaves the resident size: without it glibc kept an earlier repeat's freed output and the next "
        "stage's peak counted it; runs before 2026-12-15 08:28 were measured so): VmRSS with only the input labels "
        "in memory is the baseline; before the first run of each "
        "stage the peak (VmHWM) is reset (`/proc/self/clear_refs`); the pipeline peak is the largest peak of "
        "the matrix, build and topology stages. *Beyond the input* = pipeline peak - baseline, per voxel: the "
        "matrix ((N+1)^3 bytes), the build's face ids (4 B a surfel), rank index and dart tables, and the map. "
        "*label_regions* = that stage's own peak over the input (its int32 region image), not part of the way "
        "to the map. *Build* = the build's own peak over what existed before it (labels, matrix). Runs before "
        "2026-12-15 20:30 made the map from label_regions' region image (4 B/voxel more) and counted it.",
        "- scipy (a fresh `/usr/bin/python3` process on the raw labels the benchmark wrote): **all labels** = "
        "`find_objects(labels + 1)` (one bounding box per label value, background value 0 included), then "
        "`ndimage.label(labels[box] == value)` for every value, default structure (6-connectivity): the same "
        "partition as `label_regions`, and its total count is checked against ours. **One mask** = one "
        "`ndimage.label(labels != 0)` on the whole volume: a single binary pass, the usual "
        "connected-component benchmark, shown as a lower bound (not the same partition). scipy labels only; "
        "it has no intervoxel matrix, map or topology: compare *scipy all labels* with our `label_regions` "
        "(the same work) and with *ours: labels to map* (matrix of the labels + build: the whole way to the map, which needs no labelling first).",
        "",
        "## Label volumes",
        "",
        "| scene | N^3 | regions | label_regions s | matrix 1 thr s (M vox/s) | matrix all s (M vox/s) | build s "
        "| topology s | labels to map s (matrix + build) | scipy all labels s | scipy one mask s |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    res = sorted(doc["labels"], key=lambda r: (SCENES.index(r["scene"]), r["n"]))
    for r in res:
        s = r["stages"]
        sp = r.get("scipy")
        tot = total_map_seconds(r)
        lines.append("| %s | %d | %d | %.3f | %.3f (%.0f) | %.3f (%.0f) | %s | %s | %s | %s | %s |" % (
            r["scene"], r["n"], r["regions"], s["label_regions"]["seconds_median"],
            s["matrix_threads1"]["seconds_median"], s["matrix_threads1"].get("mvoxels_per_s", 0),
            s["matrix_threads0"]["seconds_median"], s["matrix_threads0"].get("mvoxels_per_s", 0),
            ("%.3f" % s["build"]["seconds_median"]) if r["map_ok"] else
            "refused after %.1f" % s["build"]["seconds_median"],
            ("%.3f" % s["topology"]["seconds_median"]) if r["map_ok"] else "-",
            ("%.3f" % tot) if tot else "-",
            ("%.3f" % sp["all_labels"]["seconds_median"]) if sp else "-",
            ("%.3f" % sp["one_mask"]["seconds_median"]) if sp else "-"))
    lines += [
        "",
        "| scene | N^3 | darts L0 | L1 | L2 | L3 (minimal) | vertices / edges / faces / volumes | "
        "beyond input B/voxel | label_regions B/voxel | build B/voxel | label_regions / matrix / build "
        "peak MiB | scipy all / one peak MiB |",
        "|---|---:|---:|---:|---:|---:|---|---:|---:|---:|---|---|",
    ]
    for r in res:
        d = r["darts"]
        c = r["cells"]
        s = r["stages"]
        sp = r.get("scipy")
        l3 = ("%d" % d["level3"]) if r["map_ok"] else "%d (refused, limit %d)" % (d["level3"], r["max_darts"])
        lines.append("| %s | %d | %d | %d | %d | %s | %s | %.1f | %s | %.1f | %.0f / %.0f / %.0f | %s |" % (
            r["scene"], r["n"], d["level0"], d["level1"], d["level2"], l3,
            "%d / %d / %d / %d" % (c["vertices"], c["edges"], c["faces"], c["volumes"]) if c["counted"] else "-",
            r["memory"]["extra_bytes_per_voxel"],
            ("%.1f" % r["memory"]["label_regions_extra_bytes_per_voxel"])
            if "label_regions_extra_bytes_per_voxel" in r["memory"] else "-",
            r["memory"]["build_extra_bytes_per_voxel"],
            s["label_regions"]["peak_extra_mib"], s["matrix_threads0"]["peak_extra_mib"],
            s["build"]["peak_extra_mib"],
            ("%.0f / %.0f" % (sp["all_labels"]["peak_extra_mib"], sp["one_mask"]["peak_extra_mib"])) if sp else "-"))
    coded = [r for r in res if r.get("direction_code", {}).get("ok")]
    if coded:
        lines += [
            "",
            "Direction code of the map's edges (`encode_directions`, 3 bits a linel, fictive edges included; "
            "decoded onto the image's matrix made again from the labels, then compared with the map's own "
            "matrix):",
            "",
            "| scene | N^3 | edges (fictive) | linels | code KiB | bits/voxel | map darts MiB (29 B a dart) | "
            "matrix MiB | encode s | decode s | same matrix |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
        ]
        for r in coded:
            dc = r["direction_code"]
            lines.append("| %s | %d | %d (%d) | %d | %.1f | %.4f | %.1f | %.1f | %.3f | %.3f | %s |" % (
                r["scene"], r["n"], dc["edges"], dc["fictive_edges"], dc["symbols"] - dc["edges"],
                dc["bytes"] / 1024.0, dc["bits_per_voxel"], r["darts"]["level3"] * 29 / 1048576.0,
                (r["n"] + 1) ** 3 / 1048576.0, dc["encode_seconds"], dc["decode_seconds"],
                "yes" if dc["same_matrix"] else "**no**"))
    refused = [r for r in res if not r["map_ok"]]
    if refused:
        lines += ["", "Refusals (the library's message): " + "; ".join(
            "%s %d^3: \"%s\"" % (r["scene"], r["n"], r["map_error"]) for r in refused) + "."]
    seg = doc["segmentation"]
    if seg:
        sd = doc["settings"]
        lines += [
            "",
            "## Segmentation",
            "",
            "`voxx-bench-cmap segment`, one process per case: a 1-channel NucleiPhantom %s (spacing %s um) with "
            "%d nuclei (radii 2-4 um, brightness 0.7-1 of the peak 1000 over background 10, edge 0.3 um, "
            "Poisson + read noise 2), `allowTouching` false and true; Gaussian smoothing sigma %g voxel per axis "
            "(`voxx::convolve`, mirror borders, float); `segment_by_intensity` with minimum region size %d. "
            "SNR = peak / sqrt(g (background + peak) + read noise^2) with g = peak / peakPhotons (peakPhotons "
            "solved from the SNR; `inf` = noiseless). Metrics against the phantom's ground-truth labels: "
            "foreground = the regions whose mean (of the smoothed image) is above the midpoint background + "
            "peak / 2 = %g; foreground Dice; objects = foreground regions, count error = |objects - nuclei| / "
            "nuclei; mean object Dice = per true nucleus the Dice with the foreground region overlapping it "
            "most (0 if none), averaged; matched = nuclei whose best region has Dice > 0.5 and is no other "
            "nucleus's best region. Time = `segment_by_intensity` (initial partition, its map, merging), "
            "plus `split_touching_regions` with SplitTouching, smoothing apart. With `allowTouching` nuclei "
            "may touch and overlap: two equally bright nuclei in contact form one blob that no "
            "mean-intensity criterion splits; SplitTouching splits regions that are no ellipsoid at the "
            "necks of their distance transform (Segmentation.md)." % (sd["seg_dims"].replace(",", " x "), "x".join("%g" % s for s in seg[0]["spacing"]),
                                  sd["seg_nuclei"], seg[0]["sigma_voxels"], seg[0]["min_size"], seg[0]["midpoint"]),
            "",
            "| sweep | touching | SplitTouching | SNR | threshold | nuclei | objects | count error | Dice | mean object Dice | "
            "matched | initial / final regions | segment s | smooth s | peak MiB |",
            "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|",
        ]
        for c in seg:
            lines.append("| %s | %s | %s | %s | %g | %d | %d | %.1f %% | %.3f | %.3f | %d | %d / %d | %.3f | %.3f | %.0f |" % (
                c["sweep"], "yes" if c["touching"] else "no", "yes" if c.get("split") else "no",
                fmt_snr(c["snr"]), c["threshold"], c["nuclei"],
                c["objects"], 100 * c["count_error"], c["dice"], c["mean_object_dice"], c["matched"],
                c["initial_regions"], c["final_regions"], c["segment_seconds"], c["smooth_seconds"],
                c["peak_extra_mib"]))
    lines += ["", "Charts: `cmap_time.png` (time per stage against size, beside scipy), `cmap_throughput.png`, "
              "`cmap_darts.png` (darts per level, log scale), `cmap_segmentation.png` (Dice, count error and "
              "time against SNR and against the threshold).", ""]
    write_text(path, "\n".join(lines))


def main():
    if len(sys.argv) == 5 and sys.argv[1] == "--scipy-case":
        scipy_case(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("bin", nargs="?", default=DEFAULT_BIN)
    ap.add_argument("--sizes")
    ap.add_argument("--scenes")
    ap.add_argument("--repeats", type=int)
    ap.add_argument("--snrs")
    ap.add_argument("--thresholds")
    ap.add_argument("--seg-threshold", type=float)
    ap.add_argument("--seg-snr")
    ap.add_argument("--seg-dims")
    ap.add_argument("--seg-nuclei", type=int)
    ap.add_argument("--no-scipy", action="store_true")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out-dir", default=HERE)
    ap.add_argument("--replot", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.out_dir, exist_ok=True)
    if a.replot:
        with open(os.path.join(a.out_dir, "cmap_benchmark.json")) as f:
            doc = json.load(f)
        write_markdown(doc, os.path.join(a.out_dir, "cmap_benchmark.md"))
        plot(doc, a.out_dir)
        return
    given = {k: getattr(a, k) for k in DEFAULTS if getattr(a, k) is not None}
    for k, v in DEFAULTS.items():
        if getattr(a, k) is None:
            setattr(a, k, QUICK.get(k, v) if a.quick else v)
    sizes = [int(s) for s in a.sizes.split(",") if s]
    scenes = [s for s in a.scenes.split(",") if s]
    for s in scenes:
        if s not in SCENES:
            sys.exit("unknown scene %s (one of %s)" % (s, ", ".join(SCENES)))
    snrs = [s.strip() for s in a.snrs.split(",") if s.strip()]
    thresholds = [float(t) for t in a.thresholds.split(",") if t]

    t0 = time.time()
    with open("/proc/loadavg") as f:
        load_start = f.read().split()[:3]
    versions = run_json([a.bin, "versions"])
    versions["python"] = sys.version.split()[0]
    if not a.no_scipy:
        import numpy
        import scipy
        versions["numpy"] = numpy.__version__
        versions["scipy"] = scipy.__version__

    labels = []
    with tempfile.TemporaryDirectory(prefix="voxx-cmap-") as tmp:
        for scene in scenes:
            for n in sizes:
                r = label_case(a.bin, scene, n, a.repeats, not a.no_scipy, tmp)
                s = r["stages"]
                sp = r.get("scipy")
                print("%-11s %4d^3 regions %7d  labels %.3f s  matrix %.3f/%.3f s (%.0f M/s)  build %s  "
                      "L3 %d  extra %.1f B/vox%s" % (
                          scene, n, r["regions"], s["label_regions"]["seconds_median"],
                          s["matrix_threads1"]["seconds_median"], s["matrix_threads0"]["seconds_median"],
                          s["matrix_threads0"].get("mvoxels_per_s", 0),
                          ("%.3f s" % s["build"]["seconds_median"]) if r["map_ok"] else "REFUSED",
                          r["darts"]["level3"], r["memory"]["extra_bytes_per_voxel"],
                          ("  scipy all %.3f s one %.3f s%s" % (
                              sp["all_labels"]["seconds_median"], sp["one_mask"]["seconds_median"],
                              "" if sp["count_matches"] else " COUNT MISMATCH %d" % sp["all_labels"]["components"]))
                          if sp else ""), flush=True)
                labels.append(r)
    seg = []
    # The SNR sweep also with SplitTouching (split_touching_regions after the merging).
    cases = ([("snr", s, a.seg_threshold, split) for split in (False, True) for s in snrs] +
             [("threshold", a.seg_snr, t, False) for t in thresholds])
    for sweep, snr, thr, split in cases:
        for touching in (False, True):
            c = seg_case(a.bin, a, snr, thr, touching, split)
            c["sweep"] = sweep
            print("segment %-9s touching %-5s split %-5s SNR %-4s T %4g: objects %3d/%3d Dice %.3f object Dice %.3f  "
                  "%.2f s%s" % (sweep, touching, split, snr, thr, c["objects"], c["nuclei"], c["dice"],
                                c["mean_object_dice"], c["segment_seconds"], "" if c["ok"] else "  FAILED: " + c["error"]),
                  flush=True)
            seg.append(c)

    cmd = "/usr/bin/python3 Documentation/benchmarks/cmap/run_cmap_benchmark.py"
    if os.path.abspath(a.bin) != DEFAULT_BIN:
        cmd += " " + os.path.relpath(a.bin)
    if a.quick:
        cmd += " --quick"
    for k in sorted(given):
        cmd += " --%s %s" % (k.replace("_", "-"), given[k])
    if a.no_scipy:
        cmd += " --no-scipy"
    doc = {"machine": machine_info(), "versions": versions, "command": cmd, "repeats": a.repeats,
           "settings": {"sizes": sizes, "scenes": scenes, "snrs": snrs, "thresholds": thresholds,
                        "seg_threshold": a.seg_threshold, "seg_snr": a.seg_snr, "seg_dims": a.seg_dims,
                        "seg_nuclei": a.seg_nuclei, "scipy": not a.no_scipy},
           "seconds": time.time() - t0, "loadavg_start": load_start, "labels": labels, "segmentation": seg}
    try:
        with open("/proc/loadavg") as f:
            doc["loadavg_end"] = f.read().split()[:3]
    except OSError:
        pass
    write_json(os.path.join(a.out_dir, "cmap_benchmark.json"), doc)
    write_markdown(doc, os.path.join(a.out_dir, "cmap_benchmark.md"))
    plot(doc, a.out_dir)
    print("wrote", a.out_dir)


if __name__ == "__main__":
    main()

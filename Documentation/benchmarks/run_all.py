#!/usr/bin/python3
"""Every benchmark and stability study of the suite, one command (issue 9), then the report.

  scripts/benchmark.sh            set-up as the README's commands, then this script (all runs)
  /usr/bin/python3 Documentation/benchmarks/run_all.py [--only reader,convolution,...]
  /usr/bin/python3 Documentation/benchmarks/run_all.py --report-only

Runs, each writing its JSON, Markdown and charts into its own folder under
Documentation/benchmarks/: reader, convolution, raycast (under Xvfb), cmap, mpi, scene, and the
two stability studies (the ctest scripts test_raycast_aliasing.py and
test_convolution_stability.py, whose tables go to Documentation/benchmarks/stability/). The CUDA
benchmark needs a GPU machine (CUDA/Benchmarks/run_on_gpu.sh); its JSON is charted when present.
Then every chart is copied to Documentation/figures/ (prefixed by its benchmark) and
Documentation/SpeedAccuracy.md is written from the JSON files: each section names the machine,
date and command of its own run, so a report built with --report-only (or --only) states
honestly which figures are older. Needs `source build/env.sh` and the build's benchmark programs.
"""
import argparse
import glob
import json
import os
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
from benchinfo import machine_info, write_json, write_text  # noqa: E402

BIN = os.path.join(ROOT, "build", "bin")
PY = "/usr/bin/python3"
XVFB = ["xvfb-run", "-a"] if not os.environ.get("DISPLAY") else []
RUNS = {
    "reader": [PY, "reader/run_reader_benchmark.py", os.path.join(BIN, "voxx-bench-reader")],
    "convolution": [PY, "convolution/run_convolution_benchmark.py", os.path.join(BIN, "voxx-bench-convolution")],
    "raycast": XVFB + [PY, "raycast/run_raycast_benchmark.py", os.path.join(BIN, "voxx-bench-raycast")],
    "cmap": [PY, "cmap/run_cmap_benchmark.py"],
    "mpi": [PY, "mpi/run_mpi_benchmark.py"],
    "scene": XVFB + [PY, "scene/run_scene_benchmark.py"],
    "stability": None,  # below
}
STUDIES = ["Testing/Python/test_raycast_aliasing.py", "Testing/Python/test_raycast_contrast.py", "Testing/Python/test_convolution_stability.py",
           "Testing/Python/test_segmentation_stability.py", "Testing/Python/test_segmentation_touching.py"]


def run_studies():
    out = os.path.join(HERE, "stability")
    os.makedirs(out, exist_ok=True)
    for s in STUDIES:
        env = dict(os.environ, VOXX_STUDY_OUT=out, VOXX_SOURCE_DIR=ROOT)
        r = subprocess.run(XVFB + [PY, os.path.join(ROOT, s)], env=env, capture_output=True, text=True)
        print(r.stdout[-2000:])
        if r.returncode != 0:
            sys.exit("stability study %s failed:\n%s" % (s, r.stderr[-2000:]))
    plot_studies(out)


def plot_studies(out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(16, 8))
    axes = axes.ravel()
    a = json.load(open(os.path.join(out, "stability_raycast_aliasing.json")))["rows"]
    d = [r["sample_distance_voxels"] for r in a]
    axes[0].plot(d, [r["worst_loss"] for r in a], "o-", label="worst ray")
    axes[0].plot(d, [r["mean_loss"] for r in a], "s-", label="mean over rays")
    axes[0].plot(d, [min(1, r["bound"]) for r in a], "k--", label="bound d/2")
    axes[0].axvline(1.0, color="red", lw=1, label="warning above 1 voxel/step")
    axes[0].set_xlabel("sample distance (voxels per step)")
    axes[0].set_ylabel("loss of the slab's peak (fraction)")
    axes[0].set_title("ray caster MIP, 1.5-voxel tilted slab", fontsize=9)
    axes[0].legend(fontsize=7)
    g = json.load(open(os.path.join(out, "stability_gaussian_width.json")))["rows"]
    s = [r["sigma_voxels"] for r in g]
    axes[1].semilogx(s, [r["change_over_std"] for r in g], "o-", label="change of the image / its std")
    axes[1].semilogx(s, [r["max_error_vs_scipy"] * 1e4 for r in g], "s-", label="max error vs scipy x 1e4")
    axes[1].axvline(0.3, color="red", lw=1, label="warning below 0.3 voxel")
    axes[1].set_xlabel("Gaussian sigma (voxels)")
    axes[1].set_title("convolution: Gaussian width against the grid", fontsize=9)
    axes[1].legend(fontsize=7)
    sp = os.path.join(out, "stability_segmentation_threshold.json")
    if os.path.exists(sp):
        t = json.load(open(sp))["rows"]
        x = [r["threshold"] for r in t]
        axes[2].plot(x, [r["count_error"] for r in t], "o-", label="nuclei count error")
        axes[2].plot(x, [r["size_merges"] / max(1, r["regions"]) for r in t], "s-",
                     label="size merges / regions found")
        axes[2].axhline(1.0, color="red", lw=1, label="warning above 1 (size merges > regions)")
        axes[2].set_yscale("log")
        axes[2].set_xlabel("merge threshold (intensity units)")
        axes[2].set_title("segmentation at SNR ~5: threshold against the noise", fontsize=9)
        axes[2].legend(fontsize=7)
    tp = os.path.join(out, "stability_segmentation_touching.json")
    if os.path.exists(tp):
        t = json.load(open(tp))
        for values, y, label, colour in ((t["single_fill"], 0, "regions of one nucleus", "tab:blue"),
                                         (t["merged_fill"], 1, "merged nuclei (reference: phantom labels)", "tab:orange")):
            axes[3].plot(values, [y] * len(values), "o", alpha=0.6, color=colour, label=label)
        axes[3].axvline(0.9, color="red", lw=1, label="warning below 0.9")
        axes[3].set_yticks([0, 1])
        axes[3].set_yticklabels(["one nucleus", "merged"])
        axes[3].set_ylim(-0.5, 1.5)
        axes[3].set_xlabel("EllipsoidFill (volume / moment ellipsoid)")
        axes[3].set_title("segmentation: nuclei in contact (10-40 crowded nuclei)", fontsize=9)
        axes[3].legend(fontsize=7, loc="center left")
    cp = os.path.join(out, "stability_raycast_contrast.json")
    if os.path.exists(cp):
        c = json.load(open(cp))["rows"]
        x = [r["contrast_sigma"] for r in c]
        axes[4].loglog(x, [r["maximum"]["cnr_columns"] for r in c], "o-", label="Maximum (MIP)")
        axes[4].loglog(x, [r["mean"]["cnr_columns"] for r in c], "s-", label="Mean")
        axes[4].loglog(x, [r["mean"]["cnr_analytic"] for r in c], "k--", label="Mean, analytic c L / sqrt(N)")
        axes[4].axhline(1.0, color="red", lw=1, label="CNR 1: lost in the noise")
        axes[4].set_xlabel("ball contrast (noise sigma)")
        axes[4].set_ylabel("contrast-to-noise ratio of the rays")
        axes[4].set_title("ray caster: faint ball in noise, 64 samples a ray", fontsize=9)
        axes[4].legend(fontsize=7)
    axes[5].axis("off")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "stability.png"), dpi=110)


def plot_dice_time(segs, png):
    """Segmentation accuracy against its time, every case of the map benchmark's sweep."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for touching, marker in ((False, "o"), (True, "^")):
        cs = [c for c in segs if bool(c.get("touching")) == touching]
        sc = ax.scatter([c["segment_seconds"] for c in cs], [c["mean_object_dice"] for c in cs],
                        c=[c["threshold"] for c in cs], marker=marker, cmap="viridis",
                        label="touching nuclei" if touching else "separate nuclei")
    fig.colorbar(sc, ax=ax, label="merge threshold")
    ax.set_xlabel("segmentation seconds (256x256x64, map included)")
    ax.set_ylabel("mean object Dice")
    ax.set_title("segmentation: accuracy against time (SNR and threshold sweeps)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def copy_figures():
    dest = os.path.join(ROOT, "Documentation", "figures")
    copied = []
    for png in sorted(glob.glob(os.path.join(HERE, "*", "*.png"))):
        bench = os.path.basename(os.path.dirname(png))
        name = os.path.basename(png)
        target = name if name.startswith(bench) else "%s_%s" % (bench, name)
        shutil.copyfile(png, os.path.join(dest, target))
        copied.append(target)
    return copied


def load(path):
    p = os.path.join(HERE, path)
    return json.load(open(p)) if os.path.exists(p) else None


def when(j):
    m = (j or {}).get("machine", {})
    return "%s, %s cores; %s" % (m.get("cpu", "?"), m.get("cores", "?"), m.get("date", "?"))


def newest(paths, keep=lambda j: True):
    """The newest of the JSON files (by their "date": file names sort by card before date) that
    `keep` accepts, loaded, and its path; (None, None) when none does."""
    best = (None, None)
    for p in paths:
        j = json.load(open(p))
        if keep(j) and (best[0] is None or j.get("date", "") > best[0].get("date", "")):
            best = (j, p)
    return best


def cuda_summary(raycast, filters):
    """Tables of the newest GPU runs: the ray caster's, the newest convolution with at least two
    sizes and the newest matrix pass (one run may time the matrix alone)."""
    L = []
    if raycast:
        j, path = newest(raycast)
        L += ["**Ray casting** (%s, %s, `%s`): %dx%dx%d %s to %dx%d, %d samples per ray; kernel against the "
              "floor (a minimal hardware-filtered texture ray marcher on the same card) and end-to-end frames/s "
              "(kernel, 8-bit conversion, read-back). Targets: kernel <= 1.5x floor, >= 300 frames/s."
              % (j["device"], j["date"], os.path.basename(path), j["volume"][0], j["volume"][1],
                 j["volume"][2], j["type"], j["image"][0], j["image"][1], j["samples_per_ray"]), "",
              "| scene | mode | variant | kernel ms | kernel / floor | frames/s |", "|---|---|---|---:|---:|---:|"]
        for r in j["results"]:
            L.append("| %s | %s | %s | %.2f | %.2f | %.0f |" % (r["scene"], r["mode"], r["variant"], r["kernel_ms"],
                                                              r["kernel_over_floor"], r["fps"]))
        L.append("")
    for what, keep in (("convolution", lambda j: len(j.get("convolution", {}).get("cases", [])) >= 2),
                       ("matrix", lambda j: any("gpu_kernel_ms" in r for r in j.get("matrix", [])))):
        j, path = newest(filters, keep)
        if j is None:
            continue
        L += ["**Filters, %s** (%s, %s, `%s`; CPU: the same host's %d threads; every GPU output identical to the CPU's):"
              % (what, j.get("device", "?"), j.get("date", "?"), os.path.basename(path), j.get("cpu_threads", 0)), ""]
        if what == "convolution":
            L += ["| %s, %s | GPU kernel ms | x floor | GPU end to end ms | CPU ms |" % (j["convolution"]["kernel"], j["convolution"]["type"]),
                  "|---|---:|---:|---:|---:|"]
            for r in j["convolution"]["cases"]:
                L.append("| %d^3 | %.2f | %.1f | %.1f | %.1f |" % (r["n"], r["kernel_ms"], r["kernel_over_floor"],
                                                                  r["end_to_end_ms"], r["cpu_ms"]))
        else:
            L += ["| matrix pass | GPU kernel ms | G voxels/s | x floor | CPU ms |", "|---|---:|---:|---:|---:|"]
            for r in j["matrix"]:
                if "gpu_kernel_ms" in r:
                    L.append("| %s %d^3 | %.2f | %.1f | %.1f | %.1f |" % (r["scene"], r["n"], r["gpu_kernel_ms"],
                             r["gpu_voxels_per_s"] / 1e9, r["kernel_over_floor"], r["cpu_ms"]))
        L.append("")
    return L


def report(figures, ran, last_full):
    L = ["# Speed against accuracy: every method, charted, and where each one fails", "",
         "Written by `Documentation/benchmarks/run_all.py` (run by `scripts/benchmark.sh`) on %s."
         % when({"machine": machine_info()}),
         "Benchmarks run by this invocation: %s. Every section names its own run's machine, date and "
         "command (older runs are kept, not re-dated)." % (", ".join(ran) if ran else "none (report only)")]
    if last_full:
        L.append("Last complete run of every benchmark (`scripts/benchmark.sh`): %s, %s (%s)."
                 % (last_full["date"], last_full["total"], ", ".join(last_full["ran"])))
        if last_full.get("kept"):
            L.append(last_full["kept"])
    L.append("")
    sections = [
        ("reader", "reader/reader_benchmark.json", "Reader throughput and memory",
         "reader/reader_benchmark.md", "against vtkTIFFReader on the same 512x512x500 uint16 stacks."),
        ("convolution", "convolution/convolution_benchmark.json", "Convolution: time against error",
         "convolution/convolution_benchmark.md",
         "against vtkImageGaussianSmooth and vtkImageConvolve; the cut-off sweep charts ms against the "
         "error to a 5-sigma Gaussian. The default radius factor, 3 sigmas, was chosen from it: at sigma 2 "
         "on 256^3 float32 the mean truncation error is 0.046 (data units) for 233 ms, where 2 sigmas "
         "are 14 times worse (0.67) for 19 % less time and 4 sigmas 40 times better for 34 % more "
         "(the run of 2026-12-14)."),
        ("raycast", "raycast/raycast_benchmark.json", "Ray caster: ms against error over sample distance",
         "raycast/raycast_benchmark.md",
         "against vtkFixedPointVolumeRayCastMapper and vtkGPUVolumeRayCastMapper (Mesa) per blend mode. "
         "Default sample distance in ParaView: half the smallest spacing; below one voxel per step the "
         "aliasing study (below) bounds the MIP loss by d/2."),
        ("cmap", "cmap/cmap_benchmark.json", "Segmentation: Dice/ARI against time, SNR and threshold",
         "cmap/cmap_benchmark.md", "the minimal map beside scipy.ndimage.label; the phantom sweep over SNR "
         "and merge threshold (cmap_segmentation.png)."),
        ("mpi", "mpi/mpi_benchmark.json", "One rank against two", "mpi/mpi_benchmark.md",
         "the MPI pipeline (Distributed.md)."),
        ("scene", "scene/scene_benchmark.json", "No more than a scene needs", "scene/scene_benchmark.md",
         "samples with empty-space skipping and early termination against full marching, memory with "
         "channel skip and resampling against a full load, darts of the minimal map against level 0."),
    ]
    for key, js, title, md, text in sections:
        j = load(js)
        L += ["## %s" % title, ""]
        if j is None:
            L += ["Not measured yet (`%s` absent)." % js, ""]
            continue
        L += ["%s Measured on %s. Command: `%s`. Full tables: [%s](benchmarks/%s)."
              % (text[0].upper() + text[1:], when(j), j.get("command", "see the benchmark's page"), md, md), ""]
        if key == "raycast":
            # The default sample distance: what halving it from one voxel buys, per scene and mode.
            ours = {(c["scene"], c["size"], c["blend"], c["sd"]): c["mappers"].get("voxx", {})
                    for c in j.get("cases", [])}
            extra = {}  # blend -> [(% more time, error at 1, error at 0.5)]
            for (scene, size, blend, sd), m in sorted(ours.items()):
                h = ours.get((scene, size, blend, 0.5))
                if sd != 1.0 or not h or "median_ms" not in m or "median_ms" not in h:
                    continue
                e1, e2 = m["errors"]["voxx_ref"]["mean"], h["errors"]["voxx_ref"]["mean"]
                more = 100.0 * (h["median_ms"] / m["median_ms"] - 1)
                extra.setdefault(blend, []).append((more, e1, e2, scene))
                L.append("- %s %d^2 %s: one voxel per step %.2f error (mean, 8-bit, vs the converged "
                         "reference) in %.0f ms; half a voxel %.2f in %.0f ms (%.0f %% more time)."
                         % (scene, size, blend, e1, m["median_ms"], e2, h["median_ms"], more))

            def span(blend):
                v = [x[0] for x in extra.get(blend, [])]
                return "%.0f-%.0f %%" % (min(v), max(v)) if v else "(not measured)"

            def errors(blend):
                return ", ".join("%s %.2f to %.2f" % (sc, e1, e2) for _, e1, e2, sc in extra.get(blend, []))

            L += ["", "ParaView's Voxx Ray Cast defaults to half the smallest spacing. In the run above that "
                  "cuts the error of the maximum (%s) for %s more time (and halves the aliasing bound "
                  "below); composite errors change less (%s) for %s more. VTK programs set SampleDistance "
                  "themselves." % (errors("maximum"), span("maximum"), errors("composite"), span("composite")), ""]
        if key == "cmap":
            segs = [c for c in j.get("segmentation", []) if c.get("ok")]
            if segs:
                plot_dice_time(segs, os.path.join(HERE, "cmap", "cmap_dice_vs_time.png"))
                lo = [c for c in segs if c["threshold"] == min(x["threshold"] for x in segs)]
                best = [c for c in segs if c["threshold"] == 400 and not c.get("touching")]
                if lo and best:
                    L += ["- Accuracy against time (cmap_dice_vs_time.png): at threshold %g the "
                          "segmentation takes %.1f-%.1f s with mean object Dice %.2f-%.2f; at 400 (separate "
                          "nuclei, every SNR) %.1f-%.1f s and %.2f-%.2f: a threshold inside the noise costs "
                          "both." % (lo[0]["threshold"], min(c["segment_seconds"] for c in lo),
                                      max(c["segment_seconds"] for c in lo), min(c["mean_object_dice"] for c in lo),
                                      max(c["mean_object_dice"] for c in lo), min(c["segment_seconds"] for c in best),
                                      max(c["segment_seconds"] for c in best), min(c["mean_object_dice"] for c in best),
                                      max(c["mean_object_dice"] for c in best)), ""]
                if "cmap_dice_vs_time.png" not in figures:
                    figures.append("cmap_dice_vs_time.png")
                    shutil.copyfile(os.path.join(HERE, "cmap", "cmap_dice_vs_time.png"),
                                    os.path.join(ROOT, "Documentation", "figures", "cmap_dice_vs_time.png"))
        if key == "scene":
            full = {r["blend"]: r for r in j["raycast"] if r["mode"] == "full marching"}
            for r in j["raycast"]:
                if r["mode"] == "full marching":
                    continue
                f = full[r["blend"]]
                L.append("- %s, %s: %.0f %% of full marching's samples, %.0f %% of its time, image "
                         "difference %d/255." % (r["blend"], r["mode"], 100.0 * r["samples"] / f["samples"],
                                                 100.0 * r["ms"] / f["ms"], r["max_diff"]))
            whole = j["reader"][0]
            for r in j["reader"][1:]:
                L.append("- reader, %s: %.0f %% of the whole load's memory, %.0f %% of its time."
                         % (r["mode"], 100.0 * r["output_mib"] / whole["output_mib"], 100.0 * r["ms"] / whole["ms"]))
            for r in j["map"]:
                L.append("- minimal map, %s %d^3: %.0f times fewer darts than level 0." % (r["scene"], r["n"], r["level0"] / r["level3"]))
            L += ["", "Where skipping saves 87-88 % of the samples the frame time falls by only a fifth: at "
                  "this size the fixed costs (rays, compositing, display) dominate; early termination saves "
                  "nothing on a sparse, faint scene (no ray reaches 0.99); the mean cannot skip (every sample "
                  "inside the volume counts). Resampling while reading quarters the memory but costs time "
                  "(the block means); skipping a channel halves the memory and took far less than half the "
                  "time, which we have not explained (page cache and the two-channel interleave are "
                  "candidates). The defaults: skipping on, termination at 0.99, "
                  "reader loads what is asked for.", ""]
        for f in figures:
            if f.startswith(key + "_") or f.startswith(key):
                L.append("![%s](figures/%s)" % (f, f))
        L.append("")
    L += ["## CPU against GPU", ""]
    cj = sorted(glob.glob(os.path.join(HERE, "cuda", "*.json")))
    if cj:
        L += ["CUDA results: %s (see [CUDA.md](CUDA.md))." % ", ".join("benchmarks/cuda/" + os.path.basename(p) for p in cj), ""]
        L += cuda_summary(sorted(glob.glob(os.path.join(HERE, "cuda", "results_*.json"))),
                          sorted(glob.glob(os.path.join(HERE, "cuda", "filters_*.json"))))
        L += ["![%s](figures/%s)" % (f, f) for f in figures if f.startswith("cuda")] + [""]
    else:
        L += ["No GPU measurement exists yet (CUDA.md says why); no GPU figure is given.", ""]
    L += ["## Stability: where each method fails", ""]
    a = load("stability/stability_raycast_aliasing.json")
    k = load("stability/stability_raycast_contrast.json")
    if k:
        L += ["**Ray caster, faint objects in noise: Maximum against Mean** "
              "(`Testing/Python/test_raycast_contrast.py`, in ctest): a ball of radius 10 voxels and contrast c "
              "above Gaussian noise (sigma 1) in 64^3 voxels, one ray per column; each rendering equals the "
              "numpy column maximum or mean (within 2.5/255); the CNR is that of the ball's rays against the "
              "background's.", "",
              "| contrast (sigma) | MIP CNR | Mean CNR | Mean, analytic | MIP CNR on screen | Mean CNR on screen |",
              "|---:|---:|---:|---:|---:|---:|"]
        L += ["| %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |" % (
            r["contrast_sigma"], r["maximum"]["cnr_columns"], r["mean"]["cnr_columns"], r["mean"]["cnr_analytic"],
            r["maximum"]["cnr_render"], r["mean"]["cnr_render"]) for r in k["rows"]]
        dev = max(abs(r["mean"]["cnr_columns"] / r["mean"]["cnr_analytic"] - 1) for r in k["rows"])
        L += ["", "The maximum of %d noisy samples is already %.2f sigma above the background level, so a ball "
              "fainter than about one sigma hardly raises its rays' maxima: MIP's CNR stays below 1 up to about "
              "c = 1 sigma, while the mean (noise averaged down by sqrt(N)) shows the ball from about 0.4 sigma, as "
              "the analytic c L / (sigma sqrt(N)) predicts (within %.0f %%). For this ball (a chord of about a "
              "third of each ray) the mean's CNR stays above MIP's at every contrast measured; the gap closes as "
              "the ball brightens. The mean's CNR scales with the chord L and MIP's does not, so objects much "
              "shorter than the ray favour MIP once bright (from the formula; not measured here). For faint "
              "objects in noisy stacks use Mean, or smooth first. The display's texture blends neighbouring "
              "rays (the on-screen CNR is higher). No warning: the mapper is not told the noise." % (
                  k["samples_per_ray"], k["noise_column_max_sigma"], 100 * dev), ""]
    g = load("stability/stability_gaussian_width.json")
    if a:
        L += ["**Ray caster, structures thinner than the sample distance** "
              "(`Testing/Python/test_raycast_aliasing.py`, in ctest): a tilted slab 1.5 voxels thick, "
              "maximum intensity along z, against the exact column maximum (numpy).", "",
              "| voxels per step | worst ray loss | mean loss | bound d/2 | mapper warns |", "|---:|---:|---:|---:|---|"]
        L += ["| %.1f | %.3f | %.3f | %.2f | %s |" % (r["sample_distance_voxels"], r["worst_loss"], r["mean_loss"],
                                                  r["bound"], "yes" if r["warned"] else "no") for r in a["rows"]]
        L += ["", "(At exactly one voxel per step this axis-aligned view samples the voxel centres, hence no "
              "loss there; another phase loses up to d/2.) "
              "Accuracy holds to the bound everywhere; above one voxel per step some rays lose over half "
              "the peak (the slab vanishes in stripes) and the mapper warns (once per sample distance). "
              "Pinned by the test on both sides.", ""]
    if g:
        L += ["**Convolution, Gaussians narrower than the grid and wider than the image** "
              "(`Testing/Python/test_convolution_stability.py`, in ctest), against scipy.ndimage.", "",
              "| sigma (voxels) | max error vs scipy | change / std of the image | filter warns |", "|---:|---:|---:|---|"]
        L += ["| %.2f | %.1e | %.4f | %s |" % (r["sigma_voxels"], r["max_error_vs_scipy"], r["change_over_std"],
                                             "yes" if r["warned"] else "no") for r in g["rows"]]
        L += ["", "Accurate at every width; below 0.3 voxel it stops changing the image (the grid cannot "
              "resolve the Gaussian) and warns; a kernel longer than the image is an error naming the axis.", ""]
    t = load("stability/stability_segmentation_threshold.json")
    if t:
        L += ["**Segmentation, merge threshold against the noise** "
              "(`Testing/Python/test_segmentation_stability.py`, in ctest): %d phantom nuclei at SNR about 5, "
              "Gaussian of one voxel, minimum region size 100; the reference is the phantom's placement." % t["nuclei"], "",
              "| threshold | regions (with background) | count error | size merges | segmenter warns |",
              "|---:|---:|---:|---:|---|"]
        L += ["| %d | %d | %.2f | %d | %s |" % (r["threshold"], r["regions"], r["count_error"], r["size_merges"],
                                               "yes" if r["warned"] else "no") for r in t["rows"]]
        L += ["", "Below the noise the bins fragment the image into specks that only the size rule removes; "
              "the count explodes. The segmenter warns when more regions were merged away by size than were "
              "found. The map benchmark's sweep (cmap_segmentation.png) has its best threshold at 400 (2.5 % "
              "count error, Dice 0.95 on 40 nuclei, 256x256x64).", ""]
    c = load("stability/stability_segmentation_touching.json")
    if c:
        L += ["**Segmentation, nuclei in contact** (`Testing/Python/test_segmentation_touching.py`, in ctest): "
              "10 to 40 nuclei allowed to touch in 160 x 160 x 48 voxels, Gaussian of one voxel, threshold 400, "
              "minimum region size 100; the reference is the phantom's labels (a region holding a fifth or more "
              "of two nuclei is a merge). Regions touching the image border, with cavities or under 64 voxels "
              "are not judged.", "",
              "| nuclei | regions found | count error | merged regions | merges flagged | single nuclei flagged | "
              "segmenter warns | SplitTouching: regions | count error |",
              "|---:|---:|---:|---:|---:|---:|---|---:|---:|"]
        L += ["| %d | %d | %.2f | %d | %d | %d | %s | %s | %s |" % (
            r["placed"], r["regions"], r["count_error"], r["merged"], r["flagged_merges"], r["flagged_singles"],
            "yes" if r["warned"] else "no", r.get("regions_split", "-"),
            ("%.2f" % r["count_error_split"]) if "count_error_split" in r else "-") for r in c["rows"]]
        L += ["", "Merging by mean intensity cannot part nuclei in contact (nothing dimmer lies between them): "
              "the count error grows with crowding. The segmenter detects such merges by shape: a region of one "
              "nucleus fills %.3f to %.3f of its moment ellipsoid (column `EllipsoidFill`), merges %.3f to %.3f; "
              "below 0.9 (%d of %d merges, no single nucleus) it warns. A small nucleus swallowed by a large "
              "one stays ellipsoidal and is not caught. SplitTouching splits regions at the necks of their "
              "distance transform, one piece per maximum whose dynamic is at least 5 %% of its depth, then "
              "between two fitted ellipsoids where they explain a region much better than one (Segmentation.md; "
              "since 2026-12-24 regions on the image border are split too: before, 18, 23 and 8 regions for "
              "20, 30 and 40 nuclei): the count error falls in every scene, nothing is over-split; "
              "clusters cut by the image border are not judged in this table (the SplitTouching column "
              "counts every region)." % (min(c["single_fill"]), max(c["single_fill"]),
                                                          min(c["merged_fill"]), max(c["merged_fill"]),
                                                          sum(r["flagged_merges"] for r in c["rows"]),
                                                          sum(r["merged"] for r in c["rows"])), ""]
    L += ["![%s](figures/%s)" % (f, f) for f in figures if f.startswith("stability")] + [""]
    L += ["Other pinned boundaries (tests in ctest): segmentation of nuclei at SNR 5 found one for one "
          "(Dice >= 0.95) and the gap boundary (surfaces 0.8 um apart always separated, 0.4 um loses 8 of "
          "80; touching nuclei always merge: `TestMinimalMap` RegionMerging cases, Segmentation.md); "
          "strong anisotropy in the ray caster's regression images and the convergence-order test "
          "(RayCaster.md); MPI pieces against one process (Distributed.md).", "",
          "## Not yet", "",
          "- The CPU-against-GPU chart needs the CUDA run (CUDA.md).", ""]
    return "\n".join(L)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--only", default="", help="comma-separated subset of: " + ",".join(RUNS))
    a = ap.parse_args()
    started = time.time()
    ran = []
    if not a.report_only:
        wanted = [w for w in (a.only.split(",") if a.only else RUNS) if w]
        for name in wanted:
            t = time.time()
            if name == "stability":
                run_studies()
            else:
                r = subprocess.run(RUNS[name], cwd=HERE)
                if r.returncode != 0:
                    sys.exit("benchmark %s failed (exit %d)" % (name, r.returncode))
            ran.append("%s (%.0f s)" % (name, time.time() - t))
    elif os.path.exists(os.path.join(HERE, "stability", "stability_raycast_aliasing.json")):
        plot_studies(os.path.join(HERE, "stability"))
    for cj in glob.glob(os.path.join(HERE, "cuda", "results_*.json")):
        subprocess.run([PY, os.path.join(HERE, "cuda", "plot_cuda_benchmark.py"), cj])
    for cj in glob.glob(os.path.join(HERE, "cuda", "filters_*.json")):
        subprocess.run([PY, os.path.join(HERE, "cuda", "plot_cuda_filters.py"), cj])
    figures = copy_figures()
    previous = load("run_all.json") or {}
    last_full = previous.get("last_full_run")
    if not a.report_only and not a.only:
        last_full = {"date": machine_info()["date"], "ran": ran,
                     "total": "%.0f min" % ((time.time() - started) / 60)}
    write_text(os.path.join(ROOT, "Documentation", "SpeedAccuracy.md"), report(figures, ran, last_full))
    write_json(os.path.join(HERE, "run_all.json"),
               {"machine": machine_info(), "ran": ran, "figures": figures, "last_full_run": last_full})
    print("report: Documentation/SpeedAccuracy.md; figures:", len(figures))


if __name__ == "__main__":
    main()

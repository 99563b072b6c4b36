#!/usr/bin/python3
"""Ray-cast benchmark: vtkVoxxRayCastMapper against vtkFixedPointVolumeRayCastMapper and
vtkGPUVolumeRayCastMapper (Mesa llvmpipe, software OpenGL, under Xvfb).

Every case is a fresh process of `voxx-bench-raycast render` (scene built in the process, offscreen
window of the image size, one warm-up frame, then --frames frames orbiting 360 degrees; median of
the frame times, each = vtkRenderWindow::Render() + glFinish). All mappers get the same scene,
transfer functions, camera, sample distance (in voxels of the smallest spacing), one ray per pixel
and no automatic sample-distance adjustment.

Error: the warm-up frame (initial camera) against two references of the same scene, blend and
image size, each stated in the results:
  voxx_ref  our mapper at a very small sample distance (0.1 voxel; 0.25 on the 512^3 dense scene,
            for time), early ray termination off: the converged integral of our model;
  gpu_ref   vtkGPUVolumeRayCastMapper at the same small sample distance (its converged image).
Error = mean |difference| per RGB channel in 8-bit units over the whole image (mean of the three
channels) and the maximum.

Results: raycast_benchmark.json, raycast_speed.png, raycast_speed_vs_error.png,
raycast_benchmark.md beside this script (or in --out-dir).

Usage:
  /usr/bin/python3 run_raycast_benchmark.py [path/to/voxx-bench-raycast] [--frames 8]
      [--ct-dir build/data/invesalius/Cranium] [--out-dir DIR] [--quick]
"""
import argparse
import json
import os
import plistlib
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from benchinfo import machine_info  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
DEFAULT_BIN = os.path.join(ROOT, "build", "bin", "voxx-bench-raycast")
DEFAULT_CT = os.path.join(ROOT, "build", "data", "invesalius", "Cranium")
XVFB = ["xvfb-run", "-a", "-s", "-screen 0 1024x768x24"]

MAPPERS = ["voxx", "fixedpoint", "gpu"]
LABEL = {"voxx": "vtkVoxxRayCastMapper", "fixedpoint": "vtkFixedPointVolumeRayCastMapper",
         "gpu": "vtkGPUVolumeRayCastMapper (llvmpipe)"}
COLOR = {"voxx": "#1f77b4", "fixedpoint": "#ff7f0e", "gpu": "#2ca02c"}
BLENDS = ["composite", "maximum", "average"]
SCENE_DESC = {
    "sparse": "sparse blobs 256^3 uint8 (synthetic nuclei, ~5% visible)",
    "ct": "head CT 256x256x108 int16 (invesalius-examples), spacing 0.957x0.957x1.5",
    "dense": "dense 512^3 uint16 phantom (everything visible)",
}
# Speed target against the faster VTK mapper. The CT (real data: air hidden, tissue visible) is
# judged against the dense target.
TARGET = {"sparse": 5.0, "ct": 3.0, "dense": 3.0}
REF_SD = {"sparse": 0.1, "ct": 0.1, "dense": 0.25}


def matrix(quick):
    """(scene, size, blend, sample distance) cases; what is left out is listed in SKIPPED."""
    cases = []
    for scene in ("sparse", "ct"):
        for blend in BLENDS:
            for sd in (1.0, 0.5):
                cases.append((scene, 512, blend, sd))
    for blend in BLENDS:
        cases.append(("dense", 512, blend, 1.0))
    for blend in ("composite", "maximum"):
        cases.append(("sparse", 1024, blend, 1.0))
    # speed against accuracy sweep (sparse, 512^2): 1 and 0.5 are above already
    for blend in ("composite", "maximum"):
        for sd in (2.0, 0.25):
            cases.append(("sparse", 512, blend, sd))
    if quick:
        cases = [c for c in cases if c[0] != "dense" and c[1] == 512 and c[3] in (1.0, 2.0)]
    return cases


SKIPPED = [
    "dense 512^3 at sample distance 0.5 (a frame of each mapper takes 4-5 s at distance 1 on 2 cores: "
    "the whole matrix would not fit the ~15 minute budget)",
    "1024^2 images of the CT and the dense phantom, and 1024^2 average blend (time budget); 1024^2 is "
    "measured on the sparse scene, composite and maximum, sample distance 1",
    "vtkFixedPointVolumeRayCastMapper with average blend: not supported by that mapper in VTK 9.2",
]


def run_case(binary, args, timeout):
    cmd = XVFB + [binary] + args
    t0 = time.time()
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"status": "timeout", "detail": "process killed after %d s" % timeout, "args": args}
    wall = time.time() - t0
    line = [l for l in p.stdout.splitlines() if l.startswith("{")]
    if p.returncode != 0 or not line:
        return {"status": "failed", "detail": "rc %d: %s" % (p.returncode, (p.stderr or p.stdout)[-800:]),
                "args": args}
    r = json.loads(line[-1])
    r["process_wall_s"] = round(wall, 2)
    r["args"] = args
    if p.stderr.strip():
        r["stderr_tail"] = p.stderr.strip()[-400:]
    return r


def median(xs):
    xs = sorted(xs)
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


def pool_repeats(runs):
    """One result from the repeated processes of a case and mapper: the first run's fields (scene,
    errors: the warm-up image is deterministic), frame times pooled over every run and their
    median, and each run's own median."""
    ok = [r for r in runs if r.get("status") == "ok"]
    if len(ok) != len(runs):
        bad = [r for r in runs if r.get("status") != "ok"][0]
        return dict(bad, repeats=len(runs))
    r = dict(ok[0])
    r["repeats"] = len(ok)
    r["repeat_medians_ms"] = [x["median_ms"] for x in ok]
    r["frame_ms"] = [f for x in ok for f in x["frame_ms"]]
    r["median_ms"] = median(r["frame_ms"])
    if "voxx_cast_ms" in r:
        r["voxx_cast_ms"] = [f for x in ok for f in x["voxx_cast_ms"]]
        r["voxx_median_cast_ms"] = median(r["voxx_cast_ms"])
    r["process_wall_s"] = round(sum(x.get("process_wall_s", 0) for x in ok), 2)
    return r


def key(scene, size, blend, sd=None):
    return "%s/%d/%s" % (scene, size, blend) + ("" if sd is None else "/sd%g" % sd)


def plot_speed(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = []
    for scene, size in (("sparse", 512), ("sparse", 1024), ("ct", 512), ("dense", 512)):
        g = [c for c in results["cases"] if c["scene"] == scene and c["size"] == size and c["sd"] in (1.0, 0.5)]
        if g:
            groups.append((scene, size, sorted(g, key=lambda c: (BLENDS.index(c["blend"]), -c["sd"]))))
    fig, axes = plt.subplots(len(groups), 1, figsize=(11, 3.3 * len(groups)))
    if len(groups) == 1:
        axes = [axes]
    w = 0.27
    for ax, (scene, size, g) in zip(axes, groups):
        for i, m in enumerate(MAPPERS):
            xs, vals = [], []
            for j, c in enumerate(g):
                r = c["mappers"].get(m, {})
                xs.append(j + (i - 1) * w)
                vals.append(r.get("median_ms") if r.get("status") == "ok" else 0)
            bars = ax.bar(xs, vals, w, color=COLOR[m], label=LABEL[m])
            for b, v, c in zip(bars, vals, g):
                st = c["mappers"].get(m, {}).get("status", "")
                txt = "%.0f" % v if st == "ok" else ("n/a" if st == "unsupported" else st)
                ax.annotate(txt, (b.get_x() + b.get_width() / 2, max(b.get_height(), 1)), ha="center",
                            va="bottom", fontsize=7, rotation=90)
        ax.set_yscale("log")
        ax.set_xticks(range(len(g)))
        ax.set_xticklabels(["%s\nsd %g" % (c["blend"], c["sd"]) for c in g], fontsize=8)
        ax.set_ylabel("ms / frame (median)")
        ax.set_title("%s, %d^2" % (SCENE_DESC[scene], size), fontsize=9)
        ax.set_ylim(top=ax.get_ylim()[1] * 4)
        ax.legend(fontsize=7, loc="upper left", ncol=3)
    m = results["machine"]
    fig.suptitle("Ray-cast frame time (lower is better), %s, %d cores" % (m["cpu"], m["cores"]), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def plot_sweep(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    for ax, blend in zip(axes, ("composite", "maximum")):
        for m in MAPPERS:
            for ref, ls, mk in (("voxx_ref", "-", "o"), ("gpu_ref", ":", "s")):
                pts = []
                for c in results["cases"]:
                    if c["scene"] == "sparse" and c["size"] == 512 and c["blend"] == blend:
                        r = c["mappers"].get(m, {})
                        e = r.get("errors", {}).get(ref, {})
                        if r.get("status") == "ok" and "mean" in e:
                            pts.append((c["sd"], e["mean"], r["median_ms"]))
                pts.sort()
                if not pts:
                    continue
                ax.plot([p[1] for p in pts], [p[2] for p in pts], ls, marker=mk, color=COLOR[m],
                        mfc=COLOR[m] if ref == "voxx_ref" else "none",
                        label="%s, error vs %s" % (LABEL[m], "our converged image" if ref == "voxx_ref"
                                                   else "GPU converged image"))
                if ref == "voxx_ref":
                    for sd, e, ms in pts:
                        ax.annotate("sd %g" % sd, (e, ms), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.set_xlabel("mean |error| per RGB channel (8-bit units)")
        ax.set_ylabel("ms / frame (median)")
        ax.set_yscale("log")
        ax.set_title("sparse blobs 256^3, 512^2, %s: sample distance 2, 1, 0.5, 0.25" % blend, fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6)
    fig.suptitle("Speed against accuracy (lower left is better)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def verdicts(results):
    out = []
    for c in results["cases"]:
        v = c["mappers"].get("voxx", {})
        others = [(m, c["mappers"][m]) for m in ("fixedpoint", "gpu")
                  if c["mappers"].get(m, {}).get("status") == "ok"]
        if v.get("status") != "ok" or not others:
            continue
        fm, fr = min(others, key=lambda x: x[1]["median_ms"])
        sp = fr["median_ms"] / v["median_ms"]
        row = {"case": key(c["scene"], c["size"], c["blend"], c["sd"]), "scene": c["scene"], "size": c["size"],
               "blend": c["blend"], "sd": c["sd"], "voxx_ms": v["median_ms"], "faster_vtk": fm,
               "faster_vtk_ms": fr["median_ms"], "speedup": sp, "target": TARGET[c["scene"]],
               "speed_met": sp >= TARGET[c["scene"]]}
        for ref in ("voxx_ref", "gpu_ref"):
            ev = v.get("errors", {}).get(ref, {}).get("mean")
            ef = fr.get("errors", {}).get(ref, {}).get("mean")
            row["err_voxx_" + ref] = ev
            row["err_vtk_" + ref] = ef
            row["err_met_" + ref] = (ev is not None and ef is not None and ev <= ef)
        out.append(row)
    return out


def write_markdown(results, path):
    m = results["machine"]
    L = ["# Ray-cast benchmark: vtkVoxxRayCastMapper vs vtkFixedPointVolumeRayCastMapper vs "
         "vtkGPUVolumeRayCastMapper\n"]
    L.append("Issue target: at least **3x** faster than the faster VTK mapper in each blend mode on dense data, "
             "at least **5x** on sparse data, at equal or lower error. The head CT is judged against the 3x "
             "(dense) target.\n")
    L.append("Machine: %s, %d cores, %.1f GiB RAM, %s. %s. VTK %s; OpenGL: %s, %s (software rasteriser, "
             "so vtkGPUVolumeRayCastMapper runs on the same 2 CPU cores), under Xvfb.\n"
             % (m["cpu"], m["cores"], m["ram_gib"], m["os"], m["date"], results["versions"]["vtk"],
                results["versions"]["opengl_renderer"].strip(), results["versions"]["opengl_version"].strip()))
    L.append("Command (from the repository root, after `ninja -C build voxx-bench-raycast`):\n")
    L.append("```\n%s\n```\n" % results["command"])
    L.append("Total run time: %.1f minutes.\n" % (results["total_seconds"] / 60))
    L.append("Method: each case runs %d fresh processes (`voxx-bench-raycast render`) per mapper, interleaved "
             "(ours, fixed point, GPU, ours, ...) so that a slow spell of this shared machine falls on all "
             "mappers alike; offscreen window of the image "
             "size; perspective camera (reset, elevation 20, zoom 1.4); one warm-up frame, then %d frames with "
             "Azimuth(360/%d) before each; frame time = `Render()` + `WaitForCompletion()` wall time, display "
             "included; **median** of the frames of all its processes reported. Same transfer functions (sparse: green fluorescence ramp, threshold "
             "30; CT: skin-coloured soft tissue + white bone, air hidden; dense: low opacity everywhere), opacity "
             "unit distance = smallest spacing, trilinear interpolation, no shading, one ray per pixel, "
             "automatic sample distances off, each mapper's default early termination. Sample distance (sd) "
             "is in voxels of the smallest spacing. Threads: ours = 2 std::threads, vtkFixedPoint = its 2 "
             "vtkMultiThreader threads, llvmpipe = its own threads.\n"
             % (results.get("repeats", 1), results["frames"], results["frames"]))
    L.append("Error: mean |difference| per RGB channel (8-bit units) of the warm-up frame (initial camera), "
             "averaged over the whole image including background, against **two references**: `voxx_ref` = "
             "our mapper at sd %s (sparse, CT) / %s (dense), early termination off (the converged integral); "
             "`gpu_ref` = vtkGPUVolumeRayCastMapper at the same sd. Numbers are `vs voxx_ref / vs gpu_ref`; "
             "max = largest channel difference vs voxx_ref.\n" % (REF_SD["sparse"], REF_SD["dense"]))
    L.append("| scene | image | blend | sd | mapper | ms (median) | per-run medians | error mean (vs voxx_ref / gpu_ref) | max |")
    L.append("|---|---|---|---:|---|---:|---:|---:|---:|")
    for c in results["cases"]:
        for mp in MAPPERS:
            r = c["mappers"].get(mp)
            if r is None:
                continue
            if r.get("status") != "ok":
                L.append("| %s | %d^2 | %s | %g | %s | %s | | | |" % (c["scene"], c["size"], c["blend"], c["sd"],
                                                                    LABEL[mp], r.get("status")))
                continue
            e = r.get("errors", {})
            ev = e.get("voxx_ref", {})
            eg = e.get("gpu_ref", {})
            L.append("| %s | %d^2 | %s | %g | %s | %.0f | %s | %s / %s | %s |"
                     % (c["scene"], c["size"], c["blend"], c["sd"], LABEL[mp], r["median_ms"],
                        " / ".join("%.0f" % x for x in r.get("repeat_medians_ms", [r["median_ms"]])),
                        "%.2f" % ev["mean"] if "mean" in ev else "-", "%.2f" % eg["mean"] if "mean" in eg else "-",
                        "%.0f" % ev["max"] if "max" in ev else "-"))
    L.append("")
    L.append("References (one frame, initial camera):\n")
    L.append("| reference | ms |")
    L.append("|---|---:|")
    for k, r in sorted(results["references"].items()):
        L.append("| %s | %s |" % (k, "%.0f" % r["warmup_ms"] if r.get("status") == "ok" else r.get("status")))
    L.append("")
    L.append("## Verdict\n")
    V = results["verdict"]
    L.append("Speed-up = median ms of the faster VTK mapper / ours; error condition: our mean error <= that "
             "mapper's, against each reference.\n")
    L.append("| case | ours ms | faster VTK | its ms | speed-up | target | speed | error ours/VTK vs voxx_ref | "
             "vs gpu_ref |")
    L.append("|---|---:|---|---:|---:|---:|---|---|---|")
    for v in V:
        def fmt(a, b, ok):
            if a is None or b is None:
                return "-"
            return "%.2f / %.2f %s" % (a, b, "ok" if ok else "**worse**")
        L.append("| %s | %.0f | %s | %.0f | %.2fx | %.0fx | %s | %s | %s |"
                 % (v["case"], v["voxx_ms"], v["faster_vtk"], v["faster_vtk_ms"], v["speedup"], v["target"],
                    "met" if v["speed_met"] else "**missed** (%.0f%% of target)" % (100 * v["speedup"] / v["target"]),
                    fmt(v["err_voxx_voxx_ref"], v["err_vtk_voxx_ref"], v["err_met_voxx_ref"]),
                    fmt(v["err_voxx_gpu_ref"], v["err_vtk_gpu_ref"], v["err_met_gpu_ref"])))
    L.append("")
    n = len(V)
    met = sum(1 for v in V if v["speed_met"])
    L.append("**Speed target met in %d of %d cases.** Best speed-up %.2fx, worst %.2fx.\n"
             % (met, n, max(v["speedup"] for v in V) if V else 0, min(v["speedup"] for v in V) if V else 0))
    L.append("Skipped (stated): " + "; ".join(results["skipped"]) + ".\n")
    L.extend(results.get("notes", []))
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("binary", nargs="?", default=DEFAULT_BIN)
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=3,
                    help="processes per case and mapper, run interleaved (ours, fixed point, GPU, ours, ...); "
                         "the frame times of all are pooled (median of repeats x frames)")
    ap.add_argument("--ct-dir", default=DEFAULT_CT)
    ap.add_argument("--out-dir", default=HERE)
    ap.add_argument("--frame-limit", type=float, default=60.0)
    ap.add_argument("--quick", action="store_true", help="sparse and CT at 512^2, sd 1 and 2 only (smoke test)")
    ap.add_argument("--replot", action="store_true",
                    help="only redo the charts and the .md from raycast_benchmark.json in --out-dir")
    args = ap.parse_args()
    if args.replot:
        with open(os.path.join(args.out_dir, "raycast_benchmark.json")) as f:
            results = json.load(f)
        results["verdict"] = verdicts(results)
        notes_path = os.path.join(HERE, "notes.md")
        if os.path.exists(notes_path):
            with open(notes_path) as f:
                results["notes"] = [f.read()]
        with open(os.path.join(args.out_dir, "raycast_benchmark.json"), "w") as f:
            json.dump(results, f, indent=1)
        plot_speed(results, os.path.join(args.out_dir, "raycast_speed.png"))
        plot_sweep(results, os.path.join(args.out_dir, "raycast_speed_vs_error.png"))
        write_markdown(results, os.path.join(args.out_dir, "raycast_benchmark.md"))
        return
    binary = os.path.abspath(args.binary)
    if not os.path.exists(binary):
        sys.exit("no voxx-bench-raycast at %s (build it, or pass its path)" % binary)
    with open(os.path.join(args.ct_dir, "main.plist"), "rb") as f:
        plist = plistlib.load(f)
    shape = plist["matrix"]["shape"]  # z, y, x
    ct_args = ["--ct-file", os.path.join(args.ct_dir, plist["matrix"]["filename"]),
               "--ct-dims", str(shape[2]), str(shape[1]), str(shape[0]),
               "--ct-spacing"] + [str(s) for s in plist["spacing"]]
    vp = subprocess.run(XVFB + [binary, "versions"], stdout=subprocess.PIPE, text=True, check=True)
    versions = json.loads([l for l in vp.stdout.splitlines() if l.startswith("{")][-1])
    t_start = time.time()
    results = {
        "benchmark": "CPU ray casting: vtkVoxxRayCastMapper vs vtkFixedPointVolumeRayCastMapper vs "
                     "vtkGPUVolumeRayCastMapper (llvmpipe)",
        "command": " ".join(["/usr/bin/python3", os.path.relpath(os.path.abspath(__file__), ROOT)] + sys.argv[1:]),
        "binary": binary, "machine": machine_info(), "versions": versions,
        "loadavg_start": open("/proc/loadavg").read().split()[:3],
        "frames": args.frames, "repeats": args.repeats,
        "frame_time": "vtkRenderWindow::Render() + WaitForCompletion(); median of the frames of all repeats",
        "error_metric": "mean |difference| per RGB channel in 8-bit units over the whole warm-up image "
                        "(initial camera), mean of R, G, B; max = largest single difference",
        "references": {}, "reference_sample_distance": REF_SD,
        "reference_definition": {"voxx_ref": "vtkVoxxRayCastMapper, sd = reference_sample_distance, early "
                                             "termination off, empty-space skipping on (skips zero-opacity blocks only)",
                                 "gpu_ref": "vtkGPUVolumeRayCastMapper, sd = reference_sample_distance"},
        "targets": TARGET, "skipped": SKIPPED, "cases": [],
    }
    cases = matrix(args.quick)
    tmp = tempfile.mkdtemp(prefix="voxx-raycast-bench-")
    refs = {}
    for scene, size, blend, sd in cases:
        k = key(scene, size, blend)
        if k in refs:
            continue
        refs[k] = {}
        for name, mapper, extra in (("voxx_ref", "voxx", ["--no-early-termination"]), ("gpu_ref", "gpu", [])):
            f = os.path.join(tmp, "%s-%s-%d-%s.rgb" % (name, scene, size, blend))
            a = ["render", "--scene", scene, "--mapper", mapper, "--blend", blend, "--size", str(size),
                 "--sample-distance", str(REF_SD[scene]), "--frames", "0", "--save-image", f,
                 "--frame-limit", "600"] + extra + (ct_args if scene == "ct" else [])
            r = run_case(binary, a, 900)
            results["references"][k + "/" + name] = r
            if r.get("status") == "ok":
                refs[k][name] = f
            print("ref %-28s %-8s %s %s" % (k, name, r.get("status"), "%.0f ms" % r.get("warmup_ms", 0)), flush=True)
    for scene, size, blend, sd in cases:
        c = {"scene": scene, "size": size, "blend": blend, "sd": sd, "mappers": {}}
        runs = {m: [] for m in MAPPERS}
        for rep in range(max(args.repeats, 1)):
            for mapper in MAPPERS:
                if runs[mapper] and runs[mapper][-1].get("status") != "ok":
                    continue  # unsupported or failed: once is enough
                a = ["render", "--scene", scene, "--mapper", mapper, "--blend", blend, "--size", str(size),
                     "--sample-distance", str(sd), "--frames", str(args.frames),
                     "--frame-limit", str(args.frame_limit)] + (ct_args if scene == "ct" else [])
                for name, f in refs[key(scene, size, blend)].items():
                    a += ["--ref", "%s=%s" % (name, f)]
                runs[mapper].append(run_case(binary, a, int(args.frame_limit * (args.frames + 2) + 120)))
        for mapper in MAPPERS:
            r = pool_repeats(runs[mapper])
            c["mappers"][mapper] = r
            e = r.get("errors", {})
            print("%-26s %-10s %-11s %8s ms  err %s / %s" % (
                key(scene, size, blend, sd), mapper, r.get("status"),
                "%.1f" % r["median_ms"] if r.get("status") == "ok" else "-",
                "%.2f" % e["voxx_ref"]["mean"] if "mean" in e.get("voxx_ref", {}) else "-",
                "%.2f" % e["gpu_ref"]["mean"] if "mean" in e.get("gpu_ref", {}) else "-"), flush=True)
        results["cases"].append(c)
    for f in os.listdir(tmp):
        os.remove(os.path.join(tmp, f))
    os.rmdir(tmp)
    results["total_seconds"] = time.time() - t_start
    results["loadavg_end"] = open("/proc/loadavg").read().split()[:3]
    results["verdict"] = verdicts(results)
    notes_path = os.path.join(HERE, "notes.md")
    if os.path.exists(notes_path):
        with open(notes_path) as f:
            results["notes"] = [f.read()]
    os.makedirs(args.out_dir, exist_ok=True)
    with open(os.path.join(args.out_dir, "raycast_benchmark.json"), "w") as f:
        json.dump(results, f, indent=1)
    plot_speed(results, os.path.join(args.out_dir, "raycast_speed.png"))
    plot_sweep(results, os.path.join(args.out_dir, "raycast_speed_vs_error.png"))
    write_markdown(results, os.path.join(args.out_dir, "raycast_benchmark.md"))
    print("wrote", ", ".join(os.path.join(args.out_dir, n) for n in (
        "raycast_benchmark.json", "raycast_speed.png", "raycast_speed_vs_error.png", "raycast_benchmark.md")))


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Convolution benchmark: vtkVoxxConvolution against vtkImageGaussianSmooth and vtkImageConvolve.

Each case runs in a fresh process (`voxx-bench-convolution`), so its peak memory is its own.
Cases (issue 4): 3D Gaussian sigma 2 (radius 6 = 3 sigma, the same for both filters) on 512^3
uint16 and 256^3 float32 against vtkImageGaussianSmooth; a 5^3 box and a non-separable 3^3 custom
kernel against vtkImageConvolve on the same volumes. Then a speed-against-accuracy sweep: the
Gaussian cut at 1 to 4 sigmas, error against the Gaussian cut at 5 sigmas, both filters.

Results beside this script (or in --out-dir): convolution_benchmark.json, convolution_benchmark.md,
convolution_time.png, convolution_memory.png, convolution_speed_vs_error.png. Each file is
written to a temporary name and renamed into place.

Usage:
  /usr/bin/python3 run_convolution_benchmark.py [path/to/voxx-bench-convolution] [--repeats 3]
      [--big 512] [--small 256] [--out-dir DIR]
  /usr/bin/python3 run_convolution_benchmark.py --replot   (charts and report from the JSON)
"""
import argparse
import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from benchinfo import machine_info, replace_write, write_json, write_text  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_BIN = os.path.normpath(os.path.join(HERE, "..", "..", "..", "build", "bin",
                                            "voxx-bench-convolution"))
LABEL = {"voxx": "vtkVoxxConvolution", "voxx-float": "vtkVoxxConvolution (float output)",
         "vtk-gauss": "vtkImageGaussianSmooth", "vtk-conv": "vtkImageConvolve"}
KERNEL_LABEL = {"gauss": "Gaussian sigma 2, radius 6", "box5": "box 5x5x5",
                "custom3": "custom 3x3x3 (non-separable)"}
TARGET = 2.0  # issue 4: at least 2x faster than vtkImageGaussianSmooth at equal or lower error


def run_json(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit("failed (%d): %s\n%s%s" % (p.returncode, " ".join(cmd), p.stdout, p.stderr))
    return json.loads(p.stdout)


def cases(big, small):
    out = []
    for kernel in ("gauss", "box5", "custom3"):
        for typ, n in (("uint16", big), ("float32", small)):
            impls = ["voxx", "vtk"] + (["voxx-float"] if typ == "uint16" else [])
            out.append((kernel, typ, n, impls))
    return out


def plot(results, sweep, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = {}
    for r in results:
        groups.setdefault((r["kernel"], r["type"], r["n"]), {})[r["impl"]] = r
    keys = list(groups)
    short = {"gauss": "Gaussian σ=2", "box5": "box 5³", "custom3": "custom 3³"}
    names = ["%s\n%s %d³" % (short[k], t, n) for k, t, n in keys]
    colors = {"voxx": "#1b9e77", "voxx-float": "#66c2a5", "vtk": "#d95f02"}

    for metric, ylabel, fname, log in (
            ("seconds_median", "seconds (median)", "convolution_time.png", True),
            ("extra_mib", "memory beyond input + output (MiB)", "convolution_memory.png", True)):
        fig, ax = plt.subplots(figsize=(10, 4.8))
        width = 0.27
        for i, impl in enumerate(("voxx", "voxx-float", "vtk")):
            xs, ys = [], []
            for j, key in enumerate(keys):
                if impl in groups[key]:
                    xs.append(j + (i - 1) * width)
                    ys.append(max(groups[key][impl][metric], 0.05 if log else 0))
            label = LABEL[impl] if impl != "vtk" else "vtkImageGaussianSmooth / vtkImageConvolve"
            ax.bar(xs, ys, width, label=label, color=colors[impl])
        for j, key in enumerate(keys):
            g = groups[key]
            if metric == "seconds_median" and "voxx" in g and "vtk" in g:
                ax.annotate("%.1fx" % (g["vtk"][metric] / g["voxx"][metric]),
                            (j + width, g["vtk"][metric]), ha="center", va="bottom", fontsize=8)
        if log:
            ax.set_yscale("log")
        ax.set_xticks(range(len(keys)))
        ax.set_xticklabels(names, fontsize=8)
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=8)
        ax.set_title(("Time" if metric == "seconds_median" else "Extra memory") +
                     " (speed-up of ours over VTK annotated)" * (metric == "seconds_median"))
        fig.tight_layout()
        replace_write(os.path.join(out_dir, fname), lambda p: fig.savefig(p, dpi=110, format="png"))
        plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for impl, marker in (("voxx", "o"), ("vtk", "s")):
        pts = [(r["seconds_median"] * 1000, r["error_mean"], r["radius_factor"])
               for r in sorted(sweep, key=lambda r: r["radius_factor"]) if r["impl"] == impl]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker=marker,
                label=LABEL["voxx" if impl == "voxx" else "vtk-gauss"], color=colors[impl])
        for t, e, rf in pts:
            ax.annotate("%gσ" % rf, (t, e), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("ms (median)")
    ax.set_ylabel("mean |error| vs Gaussian cut at 5σ")
    ax.set_title("Gaussian σ=2, float32 %d^3: cut-off radius sweep" % sweep[0]["n"])
    ax.legend(fontsize=8)
    fig.tight_layout()
    replace_write(os.path.join(out_dir, "convolution_speed_vs_error.png"),
                  lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)


def write_markdown(doc, path):
    m = doc["machine"]
    lines = [
        "# Convolution benchmark: vtkVoxxConvolution vs vtkImageGaussianSmooth and vtkImageConvolve",
        "",
        "Issue target: at least **%gx** faster than vtkImageGaussianSmooth at equal or lower error; "
        "memory at most input + output + one slab per thread." % TARGET,
        "",
        "Machine: %s, %s cores, %s GiB RAM, %s. %s. VTK %s." % (
            m["cpu"], m["cores"], m["ram_gib"], m["os"], m["date"], doc.get("vtk", "9.2")),
        "",
        "Command (from the repository root, after `ninja -C build voxx-bench-convolution`):",
        "",
        "```",
        doc["command"],
        "```",
        "",
        "Total run time: %.1f minutes; load average at start %s, at end %s (2 cores shared with "
        "other work: timings carry noise, the ratios within a case are the robust result)." % (
            doc["seconds"] / 60, " ".join(doc.get("loadavg_start", [])),
            " ".join(doc.get("loadavg_end", []))),
        "",
        "Method: one process per case; synthetic N^3 volume (smooth structure + uniform noise, values "
        "about 0-2400); every filter through the VTK pipeline with %d threads; time = `Update()` wall "
        "time, median of %d runs; extra memory = peak RSS during the first run minus RSS before it, minus "
        "the output; error = |output - direct double-precision 3D sum| at 20000 pseudo-random voxels at "
        "least the kernel radius from the faces (integer outputs against the clamped value). Boundary "
        "handling is not compared (VTK's filters use their own). vtkImageConvolve correlates, so it is "
        "given the mirrored kernel." % (doc["results"][0]["threads"], doc["repeats"]),
        "",
        "| kernel | data | filter | output | s (median) | speed-up | extra MiB | input / output MiB "
        "| error mean | error max |",
        "|---|---|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    groups = {}
    for r in doc["results"]:
        groups.setdefault((r["kernel"], r["type"], r["n"]), {})[r["impl"]] = r
    for (k, t, n), g in groups.items():
        for impl in ("voxx", "voxx-float", "vtk"):
            if impl not in g:
                continue
            r = g[impl]
            speed = g["vtk"]["seconds_median"] / r["seconds_median"] if impl != "vtk" else 1.0
            lines.append("| %s | %s %d^3 | %s | %s | %.3f | %.1fx | %.1f | %.0f / %.0f | %.3g | %.3g |" % (
                KERNEL_LABEL[k], t, n, r["filter"], r["output_type"], r["seconds_median"], speed,
                r["extra_mib"], r["input_mib"], r["output_mib"], r["error_mean"], r["error_max"]))
    lines += ["", "## Verdict (computed by the script)", ""]
    for (k, t, n), g in groups.items():
        if k != "gauss":
            continue
        v, w = g["voxx"], g["vtk"]
        speed = w["seconds_median"] / v["seconds_median"]
        ok = speed >= TARGET and v["error_mean"] <= w["error_mean"] * 1.0001
        lines.append("- Gaussian %s %d^3: %.1fx faster, error %.3g vs %.3g: target %s." % (
            t, n, speed, v["error_mean"], w["error_mean"], "**met**" if ok else "**not met**"))
    lines += ["", "## Speed against accuracy: Gaussian cut-off sweep", "",
              "Gaussian sigma 2 voxels on float32 %d^3, cut at 1-4 sigmas; error against the Gaussian "
              "cut at 5 sigmas (so it is the truncation error plus rounding)." % doc["sweep"][0]["n"], "",
              "| cut (sigmas) | kernel | filter | ms | error mean |", "|---:|---:|---|---:|---:|"]
    for r in sorted(doc["sweep"], key=lambda r: (r["radius_factor"], r["impl"])):
        lines.append("| %g | %d | %s | %.1f | %.3g |" % (r["radius_factor"], r["kernel_size"],
                                                       r["filter"], r["seconds_median"] * 1000,
                                                       r["error_mean"]))
    lines += ["", "Charts: `convolution_time.png`, `convolution_memory.png`, "
              "`convolution_speed_vs_error.png`.", ""]
    text = "\n".join(lines)
    write_text(path, text)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bin", nargs="?", default=DEFAULT_BIN)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--big", type=int, default=512)
    ap.add_argument("--small", type=int, default=256)
    ap.add_argument("--out-dir", default=HERE)
    ap.add_argument("--replot", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.out_dir, exist_ok=True)
    if a.replot:
        with open(os.path.join(a.out_dir, "convolution_benchmark.json")) as f:
            doc = json.load(f)
        write_markdown(doc, os.path.join(a.out_dir, "convolution_benchmark.md"))
        plot(doc["results"], doc["sweep"], a.out_dir)
        return
    t0 = time.time()
    with open("/proc/loadavg") as f:
        load_start = f.read().split()[:3]
    results = []
    for kernel, typ, n, impls in cases(a.big, a.small):
        for impl in impls:
            r = run_json([a.bin, kernel, impl, typ, str(n), str(a.repeats)])
            print("%-8s %-7s %4d %-10s %8.3f s  extra %7.1f MiB  err %.3g" % (
                kernel, typ, n, impl, r["seconds_median"], r["extra_mib"], r["error_mean"]), flush=True)
            results.append(r)
    sweep = []
    for rf in (1, 1.5, 2, 2.5, 3, 4):
        for impl in ("voxx", "vtk"):
            r = run_json([a.bin, "gauss", impl, "float32", str(a.small), str(a.repeats), str(rf), "5"])
            print("sweep %gσ %-5s %8.1f ms err %.3g" % (rf, impl, r["seconds_median"] * 1000,
                                                        r["error_mean"]), flush=True)
            sweep.append(r)
    cmd = "/usr/bin/python3 Documentation/benchmarks/convolution/run_convolution_benchmark.py"
    if os.path.abspath(a.bin) != DEFAULT_BIN:
        cmd += " " + os.path.relpath(a.bin)
    if a.repeats != 3 or a.big != 512 or a.small != 256:
        cmd += " --repeats %d --big %d --small %d" % (a.repeats, a.big, a.small)
    doc = {"machine": machine_info(), "command": cmd, "repeats": a.repeats,
           "seconds": time.time() - t0, "loadavg_start": load_start, "results": results,
           "sweep": sweep}
    try:
        with open("/proc/loadavg") as f:
            doc["loadavg_end"] = f.read().split()[:3]
    except OSError:
        pass
    write_json(os.path.join(a.out_dir, "convolution_benchmark.json"), doc)
    write_markdown(doc, os.path.join(a.out_dir, "convolution_benchmark.md"))
    plot(results, sweep, a.out_dir)
    print("wrote", a.out_dir)


if __name__ == "__main__":
    main()

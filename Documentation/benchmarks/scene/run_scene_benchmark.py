#!/usr/bin/python3
""""No more than a scene needs", measured (issue 9): what each economy saves and what it costs.

- Ray caster: samples taken and frame time with empty-space skipping and early termination,
  against full marching (both off), on a sparse nuclei phantom (256x256x96 uint16, one
  channel) at 512^2, composite / maximum / mean; the image difference to full marching.
- Reader: output bytes and read time of a two-channel stack loaded whole, with one channel
  skipped, and resampled 2x2x1 (block mean) while reading.
- Map: darts of the minimal map against level 0 (24 per voxel), from the map benchmark's JSON
  (Documentation/benchmarks/cmap/cmap_benchmark.json).

Results beside this script (or --out-dir): scene_benchmark.json, scene_benchmark.md,
scene_economy.png. Needs a display for the renders (xvfb-run) and `source build/env.sh`.

Usage: xvfb-run -a /usr/bin/python3 run_scene_benchmark.py [--repeats 5] [--out-dir DIR]
       /usr/bin/python3 run_scene_benchmark.py --replot
"""
import argparse
import json
import os
import statistics
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "Testing", "MPI"))
sys.path.insert(0, os.path.join(ROOT, "Testing", "Python"))
from benchinfo import machine_info, replace_write, write_json, write_text  # noqa: E402


def raycast_study(repeats):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter
    from voxx import vtkVoxxPhantomSource
    from voxx_testing import offscreen_volume

    src = vtkVoxxPhantomSource()
    src.SetDimensions(256, 256, 96)
    src.SetNumberOfNuclei(30)
    src.SetNumberOfChannels(1)
    src.Update()
    img = src.GetOutput()
    mapper, ren, win = offscreen_volume(img, [(0, 0, 0, 0), (1500, 0.2, 1.0, 0.3)],
                                        [(0, 0.0), (300, 0.0), (1500, 0.6)], (512, 512))
    mapper.SetSampleDistance(min(img.GetSpacing()))
    ren.ResetCamera()
    ren.GetActiveCamera().Elevation(25)
    ren.GetActiveCamera().Azimuth(30)
    ren.ResetCameraClippingRange()

    def frame():
        g = vtkWindowToImageFilter()
        g.SetInput(win)
        g.ReadFrontBufferOff()
        g.ShouldRerenderOff()
        g.Update()
        return vtk_to_numpy(g.GetOutput().GetPointData().GetScalars()).astype(int)

    rows = []
    for blend in ("composite", "maximum", "average"):
        getattr(mapper, {"composite": "SetBlendModeToComposite", "maximum": "SetBlendModeToMaximumIntensity",
                         "average": "SetBlendModeToAverageIntensity"}[blend])()
        full = None
        for name, ess, et in (("full marching", 0, 1.0), ("empty-space skipping", 1, 1.0),
                              ("early termination", 0, 0.99), ("both", 1, 0.99)):
            if blend != "composite" and et < 1.0:
                continue  # early termination is a composite economy
            mapper.SetEmptySpaceSkipping(ess)
            mapper.SetEarlyTerminationOpacity(et)
            win.Render()
            times = []
            for _ in range(repeats):
                t = time.perf_counter()
                win.Render()
                times.append(time.perf_counter() - t)
            image = frame()
            if full is None:
                full = image
            d = np.abs(image - full)
            rows.append({"blend": blend, "mode": name, "samples": int(mapper.GetLastSampleCount()),
                         "skipped": int(mapper.GetLastSkippedSampleCount()),
                         "ms": 1000 * statistics.median(times),
                         "max_diff": int(d.max()), "mean_diff": float(d.mean())})
            print(rows[-1], flush=True)
    return rows


def reader_study(repeats, work):
    from mpi_data import make_stack
    from voxx import vtkVoxxTIFFStackReader

    path = os.path.join(work, "stack.tif")
    make_stack(path, (256, 256, 96), nuclei=30)
    rows = []
    for name, setup in (("whole (2 channels)", lambda r: None),
                        ("channel 1 skipped", lambda r: r.SetChannelEnabled(1, False)),
                        ("resampled 2x2x1 (mean)", lambda r: r.SetResampleFactors(2, 2, 1))):
        times, size = [], 0
        for _ in range(repeats):
            r = vtkVoxxTIFFStackReader()
            r.SetFileName(path)
            r.UpdateInformation()
            setup(r)
            t = time.perf_counter()
            r.Update()
            times.append(time.perf_counter() - t)
            size = r.GetOutput().GetPointData().GetScalars().GetActualMemorySize() * 1024
        rows.append({"mode": name, "output_mib": size / 2**20, "ms": 1000 * statistics.median(times)})
        print(rows[-1], flush=True)
    return rows


def map_study():
    with open(os.path.join(ROOT, "Documentation", "benchmarks", "cmap", "cmap_benchmark.json")) as f:
        cm = json.load(f)
    rows = []
    for case in cm.get("labels", []):
        d = case.get("darts") or {}
        if case.get("map_ok") and d.get("level3"):
            rows.append(dict(scene=case["scene"], n=case["n"], **{k: d.get(k) for k in
                                                                ("level0", "level1", "level2", "level3")}))
    return rows, cm.get("machine", {}).get("date", "")


def plot(result, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    rc = result["raycast"]
    labels = ["%s\n%s" % (r["blend"], r["mode"]) for r in rc]
    axes[0].bar(range(len(rc)), [r["samples"] / 1e6 for r in rc], color="tab:green")
    axes[0].set_xticks(range(len(rc)))
    axes[0].set_xticklabels(labels, rotation=70, fontsize=6)
    axes[0].set_ylabel("samples taken (millions)")
    ax2 = axes[0].twinx()
    ax2.plot(range(len(rc)), [r["ms"] for r in rc], "ko-")
    ax2.set_ylabel("ms per frame (dots)")
    axes[0].set_title("ray caster, 512^2, sparse phantom", fontsize=9)
    rd = result["reader"]
    axes[1].bar(range(len(rd)), [r["output_mib"] for r in rd], color="tab:blue")
    axes[1].set_xticks(range(len(rd)))
    axes[1].set_xticklabels([r["mode"] for r in rd], rotation=20, fontsize=7)
    axes[1].set_ylabel("output MiB")
    axes[1].set_title("reader, 256x256x96x2 uint16", fontsize=9)
    mp = result["map"]
    if mp:
        axes[2].bar(range(len(mp)), [r["level0"] / r["level3"] for r in mp], color="tab:purple")
        axes[2].set_xticks(range(len(mp)))
        axes[2].set_xticklabels(["%s %s^3" % (r["scene"], r["n"]) for r in mp], rotation=30, fontsize=7)
        axes[2].set_yscale("log")
        axes[2].set_ylabel("darts level 0 / minimal map")
        axes[2].set_title("minimal map against level 0", fontsize=9)
    fig.suptitle("No more than a scene needs - %s, %s" % (result["machine"]["cpu"], result["machine"]["date"][:10]), fontsize=9)
    fig.tight_layout()
    replace_write(png, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))


def report(result):
    L = ["# No more than a scene needs: what each economy saves", "",
         "Machine: %(cpu)s, %(cores)s cores, %(ram_gib)s GiB, %(os)s; %(date)s." % result["machine"], "",
         "Command: `%s`" % result["command"], "",
         "## Ray caster (256x256x96 uint16 nuclei phantom, 512^2, sample distance = spacing)", "",
         "| blend | economy | samples | skipped | ms (median) | max / mean difference to full marching (8-bit) |",
         "|---|---|---:|---:|---:|---:|"]
    for r in result["raycast"]:
        L.append("| %s | %s | %d | %d | %.1f | %d / %.3f |" % (r["blend"], r["mode"], r["samples"], r["skipped"],
                                                         r["ms"], r["max_diff"], r["mean_diff"]))
    L += ["", "## Reader (two-channel 256x256x96 uint16 ImageJ stack)", "",
          "| load | output MiB | ms (median) |", "|---|---:|---:|"]
    for r in result["reader"]:
        L.append("| %s | %.1f | %.1f |" % (r["mode"], r["output_mib"], r["ms"]))
    L += ["", "## Minimal map against level 0 (from the map benchmark, %s)" % result.get("map_date", ""), "",
          "| scene | N^3 | darts level 0 | level 1 | level 2 | minimal (level 3) | level 0 / minimal |",
          "|---|---:|---:|---:|---:|---:|---:|"]
    for r in result["map"]:
        L.append("| %s | %s | %d | %d | %d | %d | %.0f |" % (r["scene"], r["n"], r["level0"], r["level1"] or 0,
                                                          r["level2"] or 0, r["level3"], r["level0"] / r["level3"]))
    L += ["", "![economies](scene_economy.png)", ""]
    return "\n".join(L)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out-dir", default=HERE)
    ap.add_argument("--replot", action="store_true")
    a = ap.parse_args()
    js = os.path.join(a.out_dir, "scene_benchmark.json")
    if a.replot:
        with open(js) as f:
            result = json.load(f)
    else:
        work = tempfile.mkdtemp(prefix="voxx_scene_")
        mp, map_date = map_study()
        result = {"machine": machine_info(), "repeats": a.repeats,
                  "command": "xvfb-run -a /usr/bin/python3 Documentation/benchmarks/scene/run_scene_benchmark.py --repeats %d" % a.repeats,
                  "raycast": raycast_study(a.repeats), "reader": reader_study(a.repeats, work),
                  "map": mp, "map_date": map_date}
        write_json(js, result)
    plot(result, os.path.join(a.out_dir, "scene_economy.png"))
    write_text(os.path.join(a.out_dir, "scene_benchmark.md"), report(result))
    print(report(result))


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Chart and Markdown table of a voxx-cuda-bench-filters JSON result (CUDA/Benchmarks/BenchFilters.cu).

    /usr/bin/python3 Documentation/benchmarks/cuda/plot_cuda_filters.py \
        Documentation/benchmarks/cuda/filters_<card>_<date>.json

writes, beside the JSON and with its name, a chart (.png) and a Markdown table (.md): CPU against
GPU time over the volume size for the Gaussian and the intervoxel matrix (as the thesis's Fig. 4.8
charts CPU against GPU map extraction), and each GPU kernel against its floor (a device-to-device
copy moving the pass's minimum bytes, measured in the same program).
It only draws what the JSON holds (measured on the GPU and host named there); it measures nothing.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(path):
    with open(path) as f:
        data = json.load(f)
    conv = [c for c in data["convolution"]["cases"] if "kernel_ms" in c]
    mat = [c for c in data["matrix"] if "gpu_kernel_ms" in c]
    scenes = []
    for c in mat:
        if c["scene"] not in scenes:
            scenes.append(c["scene"])

    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(16, 4.8))
    vox = [c["voxels"] for c in conv]
    ax1.loglog(vox, [c["cpu_ms"] for c in conv], "o-", label="CPU core, %d threads" % data["cpu_threads"])
    ax1.loglog(vox, [c["end_to_end_ms"] for c in conv], "s-", label="GPU end to end (copies included)")
    ax1.loglog(vox, [c["kernel_ms"] for c in conv], "^-", label="GPU kernel (%s)" % conv[0].get("kernel", "separable, shared ring"))
    if all("shared_ring_kernel_ms" in c for c in conv):
        ax1.loglog(vox, [c["shared_ring_kernel_ms"] for c in conv], "v--", label="GPU kernel (separable, shared ring)")
    ax1.loglog(vox, [c["floor_copy_ms"] for c in conv], "k:", label="GPU floor (device copy)")
    ax1.set_xlabel("voxels (N^3, N = %s)" % ", ".join(str(c["n"]) for c in conv))
    ax1.set_ylabel("time (ms)")
    ax1.set_title("Gaussian sigma 2, uint16")
    ax1.legend(fontsize=8)

    for s in scenes:
        cs = [c for c in mat if c["scene"] == s]
        v = [c["voxels"] for c in cs]
        line, = ax2.loglog(v, [c["cpu_ms"] for c in cs], "o-", label="CPU %s" % s)
        ax2.loglog(v, [c["gpu_kernel_ms"] for c in cs], "^--", color=line.get_color(), label="GPU kernel %s" % s)
    if mat:
        ax2.loglog([c["voxels"] for c in mat if c["scene"] == scenes[0]],
                   [c["floor_ms"] for c in mat if c["scene"] == scenes[0]], "k:", label="GPU floor (5 B/voxel copy)")
    ax2.set_xlabel("voxels")
    ax2.set_ylabel("time (ms)")
    ax2.set_title("Intervoxel matrix: CPU against GPU")
    ax2.legend(fontsize=7)

    labels, gvs, cvs = [], [], []
    for c in mat:
        labels.append("%s\n%d^3" % (c["scene"], c["n"]))
        gvs.append(c["gpu_voxels_per_s"] / 1e9)
        cvs.append(c["cpu_voxels_per_s"] / 1e9)
    xs = range(len(labels))
    ax3.bar([x - 0.2 for x in xs], gvs, 0.4, label="GPU kernel")
    ax3.bar([x + 0.2 for x in xs], cvs, 0.4, label="CPU core")
    ax3.axhline(100, color="red", linestyle="--", linewidth=1, label="target 100 G voxels/s")
    ax3.set_yscale("log")
    ax3.set_xticks(list(xs))
    ax3.set_xticklabels(labels, fontsize=6, rotation=90)
    ax3.set_ylabel("G voxels/s")
    ax3.set_title("Matrix pass throughput")
    ax3.legend(fontsize=8)
    fig.suptitle("%s, host %d threads; %s; %s" % (data["device"], data["host_threads"], data["date"], data["command"]),
                 fontsize=8)
    fig.tight_layout()
    base = os.path.splitext(path)[0]
    fig.savefig(base + ".png", dpi=110)

    lines = ["# %s — GPU filters against the CPU core" % data["device"], "",
             "Measured %s by `%s` (host: %d hardware threads; CPU runs with %d)." % (
                 data["date"], data["command"], data["host_threads"], data["cpu_threads"]), "",
             "## Gaussian sigma 2 (radius 6, Clamp), uint16", "",
             "| N | GPU kernel | kernel ms | shared-ring kernel ms | floor ms | kernel/floor | GPU end to end ms | CPU ms | CPU/GPU e2e | identical |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for c in conv:
        ring = "%.3f" % c["shared_ring_kernel_ms"] if "shared_ring_kernel_ms" in c else "—"
        lines.append("| %d | %s | %.3f | %s | %.3f | %.2f | %.1f | %.1f | %.1f | %s |" % (
            c["n"], c.get("kernel", "separable, shared ring"), c["kernel_ms"], ring, c["floor_copy_ms"], c["kernel_over_floor"],
            c["end_to_end_ms"], c["cpu_ms"], c["cpu_ms"] / c["end_to_end_ms"], "yes" if c["identical"] else "**no**"))
    lines += ["", "## Intervoxel matrix", "",
              "| scene | N | regions | GPU kernel ms | G voxels/s | floor ms | kernel/floor | CPU ms | CPU/GPU kernel | identical |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for c in data["matrix"]:
        if "gpu_kernel_ms" not in c:
            lines.append("| %s | %d | — | %s | | | | | | |" % (c["scene"], c["n"], c.get("skipped", c.get("error", ""))))
            continue
        lines.append("| %s | %d | %d | %.3f | %.1f | %.3f | %.2f | %.1f | %.1f | %s |" % (
            c["scene"], c["n"], c["regions"], c["gpu_kernel_ms"], c["gpu_voxels_per_s"] / 1e9, c["floor_ms"],
            c["kernel_over_floor"], c["cpu_ms"], c["cpu_over_gpu_kernel"], "yes" if c["identical"] else "**no**"))
    with open(base + ".md", "w") as f:
        f.write("\n".join(lines) + "\n")
    print("wrote", base + ".png", base + ".md")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])

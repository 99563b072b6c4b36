#!/usr/bin/env python3
"""Chart and Markdown table of a voxx-cuda-bench-raycast JSON result (CUDA/Benchmarks/BenchRayCast.cu).

    /usr/bin/python3 Documentation/benchmarks/cuda/plot_cuda_benchmark.py \
        Documentation/benchmarks/cuda/cuda_raycast_benchmark.json

writes, beside the JSON and with its name, a chart (.png, or the path given second) and a Markdown
table (.md).
It only draws what the JSON holds (measured on the GPU named there); it measures nothing itself.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))


def main(path, figure=None):
    with open(path) as f:
        data = json.load(f)
    res = data["results"]
    cases = []
    for r in res:
        key = (r["scene"], r["mode"])
        if key not in cases:
            cases.append(key)
    by = {(r["scene"], r["mode"], r["variant"]): r for r in res}
    labels = ["%s\n%s" % c for c in cases]
    # Variant names: since 2026-12-15 (second run) "exact" is the mapper's default (exact
    # filtering, skipping, termination) and "hardware" the same with the texture unit's filtering;
    # the first run (07:59 UTC) called hardware filtering "default" and exact "default-exact-filtering".
    # Since 2026-12-25 14:00 the JSON names the mapper's default ("mapper_default_variant": float).
    names = {r["variant"] for r in res}
    default = data.get("mapper_default_variant", "exact")
    if "exact" in names:
        variants = [("exact", "ours, exact filtering" + (" (default)" if default == "exact" else ""))]
        if "exact-no-skip" in names:
            variants.append(("exact-no-skip", "ours, exact, no skipping"))
        # Since 2026-12-25 08:2x: "exact" reads the gather texture, "exact-copy" the linear
        # copy, and "float" is Filtering::Float.
        if "exact-copy" in names:
            variants.append(("exact-copy", "ours, exact, from the linear copy"))
        if "float" in names:
            variants.append(("float", "ours, float filtering" + (" (default)" if default == "float" else "")))
        variants += [("hardware", "ours, hardware filtering"),
                     ("no-skip-no-termination", "ours, hardware, every sample")]
    else:
        variants = [("default", "ours, hardware filtering"),
                    ("no-skip-no-termination", "ours, hardware, every sample"),
                    ("default-exact-filtering", "ours, exact filtering")]
    first = variants[0][0]

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(13, 4.8))
    n = len(variants) + 1
    w = 0.8 / n
    xs = range(len(cases))
    ax1.bar([x - 0.4 + w / 2 for x in xs], [by[(c[0], c[1], first)]["floor_kernel_ms"] for c in cases],
            w, label="floor (texture ray marcher)", color="#888888")
    for i, (v, name) in enumerate(variants):
        ax1.bar([x - 0.4 + w / 2 + (i + 1) * w for x in xs],
                [by[(c[0], c[1], v)]["kernel_ms"] if (c[0], c[1], v) in by else 0 for c in cases], w, label=name)
    ax1.set_xticks(list(xs))
    ax1.set_xticklabels(labels)
    ax1.set_ylabel("kernel time per frame (ms)")
    ax1.set_title("Kernel vs floor, %d samples per ray" % data["samples_per_ray"])
    ax1.legend(fontsize=8)

    for i, (v, name) in enumerate(variants):
        ax2.bar([x - 0.4 + w / 2 + i * w for x in xs],
                [by[(c[0], c[1], v)]["fps"] if (c[0], c[1], v) in by else 0 for c in cases], w, label=name)
    ax2.axhline(300, color="red", linestyle="--", linewidth=1, label="target 300 frames/s")
    ax2.set_xticks(list(xs))
    ax2.set_xticklabels(labels)
    ax2.set_ylabel("end-to-end frames/s (kernel + 8-bit read-back)")
    ax2.set_title("End to end at %dx%d" % tuple(data["image"]))
    ax2.legend(fontsize=8)
    fig.suptitle("voxx::cuda ray caster, %s, %dx%dx%d uint16, %s" % (
        data["device"], data["volume"][0], data["volume"][1], data["volume"][2], data["date"][:10]))
    fig.tight_layout()
    out = figure or os.path.splitext(path)[0] + ".png"
    fig.savefig(out, dpi=110)
    print("wrote", out)

    lines = ["# CUDA ray caster benchmark", "",
             "Device: **%s** (compute %s, %d MiB), CUDA driver %d, runtime %d; %s." % (
                 data["device"], data["compute_capability"], data["device_memory_mib"], data["cuda_driver"],
                 data["cuda_runtime"], data["date"]),
             "Command: `%s`." % data["command"], "",
             "Volume %dx%dx%d %s, image %dx%d, %d samples per ray (rays down z), %d frames per case "
             "(medians). Kernel: CUDA events around the ray-casting kernel. Frame: host wall clock of "
             "`ray_cast_rgba8` (table check, kernel, 8-bit image into pinned memory, synchronised); the "
             "display (an OpenGL texture in VTK) is not part of it: the GPU machine has no VTK." % (
                 data["volume"][0], data["volume"][1], data["volume"][2], data["type"], data["image"][0],
                 data["image"][1], data["samples_per_ray"], data["frames_per_case"]), "",
             "| scene | mode | variant | floor ms | kernel ms | kernel / floor | frame ms | frames/s | samples/frame | Gsamples/s | block grid |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in res:
        grid = ("yes" if r["block_grid_used"] else "no") if "block_grid_used" in r else "—"
        lines.append("| %s | %s | %s | %.3f | %.3f | %.2f | %.3f | %.0f | %.3g | %.0f | %s |" % (
            r["scene"], r["mode"], r["variant"], r["floor_kernel_ms"], r["kernel_ms"], r["kernel_over_floor"],
            r["frame_ms"], r["fps"], r["samples_per_frame"], r["gsamples_per_s"], grid))
    lines += ["", "Upload (host → 3D texture, block grid on the device):", ""]
    for u in data["uploads"]:
        extra = ""
        if "device_bytes" in u:
            extra = ", %d MiB on the device (%s)" % (u["device_bytes"] >> 20, "gather texture" if u.get("gather_texture")
                                                    else ("linear copy" if u.get("linear_copy") else "array only"))
        lines.append("- %s: %.1f ms (%.2f GB/s from the host)%s" % (u["scene"], u["seconds"] * 1e3, u["gb_per_s"], extra))
    lines += ["", "Largest difference between the floor's image and ours with every sample taken (the same "
              "samples): %g (8-bit units)." % data["floor_vs_ours_max_8bit_difference"], ""]
    if "gather_vs_copy_identical" in data:
        lines += ["Exact images from the gather texture and from the linear copy identical in every case: %s." % (
            "yes" if data["gather_vs_copy_identical"] else "NO"), ""]
    md = os.path.splitext(path)[0] + ".md"
    with open(md, "w") as f:
        f.write("\n".join(lines))
    print("wrote", md)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "cuda_raycast_benchmark.json"),
         sys.argv[2] if len(sys.argv) > 2 else None)

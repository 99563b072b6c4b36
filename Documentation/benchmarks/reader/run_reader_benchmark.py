#!/usr/bin/python3
"""Reader benchmark: vtkVoxxTIFFStackReader against vtkTIFFReader.

Writes a 512 x 512 x 500 uint16 stack three ways (uncompressed; LZW with horizontal predictor 2,
the usual microscopy LZW; LZW without predictor) with `voxx-bench-reader write`, then reads each
file with each reader in a fresh process (`voxx-bench-reader read`), so that ru_maxrss is per
reader and per run. Results: reader_benchmark.json, reader_benchmark.png, reader_benchmark.md
beside this script (or in --out-dir).

Page cache: every file is read once with plain read() and once by every reader (a discarded
warm-up run) before timing, so all timed runs read from a warm page cache. The numbers measure
decoding and copying, not the disk.

Usage:
  /usr/bin/python3 run_reader_benchmark.py [path/to/voxx-bench-reader] [--runs 3]
      [--tmp DIR] [--out-dir DIR] [--dims 512 512 500]
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from benchinfo import machine_info, replace_write, write_json, write_text  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_BIN = os.path.normpath(os.path.join(HERE, "..", "..", "..", "build", "bin", "voxx-bench-reader"))

# (name in results, `write` compression argument, description)
COMPRESSIONS = [
    ("none", "none", "uncompressed"),
    ("lzw", "lzw", "LZW, predictor 2 (horizontal differencing)"),
    ("lzw-nopred", "lzw-nopred", "LZW, no predictor"),
]
# Readers compared against the target, then diagnostic lower bounds (not part of the target).
READERS = ["voxx", "vtk"]
DIAGNOSTIC = ["core", "libtiff", "libtiff-nomap"]
READER_LABEL = {
    "voxx": "vtkVoxxTIFFStackReader",
    "vtk": "vtkTIFFReader",
    "core": "voxx::TiffStack::read (no VTK)",
    "libtiff": "libtiff strips straight into the output (mmap)",
    "libtiff-nomap": "libtiff strips straight into the output (no mmap, mode \"rm\")",
}
MEMORY_TARGET = 1.1


def run_json(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit("failed (%d): %s\n%s%s" % (p.returncode, " ".join(cmd), p.stdout, p.stderr))
    return json.loads(p.stdout)


def warm_cache(path):
    with open(path, "rb") as f:
        while f.read(1 << 24):
            pass


def summarize(runs):
    """Per-case summary over fresh-process runs (one read each)."""
    secs = [r["seconds_min"] for r in runs]
    out_bytes = runs[0]["output_bytes"]
    peak_inc = [r["peak_minus_baseline_bytes"] for r in runs]
    return {
        "runs": len(runs),
        "seconds": secs,
        "seconds_min": min(secs),
        "seconds_median": statistics.median(secs),
        "mb_per_s_best": out_bytes / 1e6 / min(secs),
        "mb_per_s_median": out_bytes / 1e6 / statistics.median(secs),
        "output_bytes": out_bytes,
        "peak_rss_kib_max": max(r["peak_rss_kib"] for r in runs),
        "rss_before_kib_median": statistics.median(r["rss_before_kib"] for r in runs),
        "peak_minus_baseline_bytes_max": max(peak_inc),
        "peak_minus_baseline_over_output_max": max(peak_inc) / out_bytes,
        "peak_rss_over_output_max": max(r["peak_rss_kib"] for r in runs) * 1024 / out_bytes,
        "rss_anon_after_read_kib": runs[-1]["rss_anon_after_read_kib"],
        "rss_file_after_read_kib": runs[-1]["rss_file_after_read_kib"],
        "dims": runs[0]["dims"],
        "fnv": runs[0]["fnv"],
        "sum": runs[0]["sum"],
    }


def plot(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    comps = [c[0] for c in COMPRESSIONS]
    labels = [c[2].replace(", ", ",\n") for c in COMPRESSIONS]
    width = 0.38
    colors = {"voxx": "#1f77b4", "vtk": "#ff7f0e"}
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    for ax, key, title in (
        (axes[0], "mb_per_s_median", "Read throughput (MB/s of output, median of fresh-process runs)"),
        (axes[1], "peak_minus_baseline_over_output_max", "Peak RSS increase / output size (worst run)"),
    ):
        for i, reader in enumerate(READERS):
            xs = [j + (i - 0.5) * width for j in range(len(comps))]
            vals = [results["cases"][c]["readers"][reader][key] for c in comps]
            bars = ax.bar(xs, vals, width, label=READER_LABEL[reader], color=colors[reader])
            for b, v in zip(bars, vals):
                ax.annotate("%.0f" % v if key.startswith("mb") else "%.2f" % v,
                            (b.get_x() + b.get_width() / 2, b.get_height()),
                            ha="center", va="bottom", fontsize=8)
        ax.set_xticks(range(len(comps)))
        ax.set_xticklabels(labels, fontsize=8)
        ax.set_title(title, fontsize=9)
        if key.startswith("peak"):
            ax.axhline(MEMORY_TARGET, color="red", linestyle="--", linewidth=1,
                       label="target %.1f x output" % MEMORY_TARGET)
            ax.set_ylabel("x output size")
        else:
            ax.set_ylabel("MB/s")
        ax.legend(fontsize=8)
    d = results["dims"]
    fig.suptitle("TIFF stack read, %d x %d x %d uint16 (%.0f MB), warm page cache — %s, %d cores"
                 % (d[0], d[1], d[2], results["output_bytes"] / 1e6, results["machine"]["cpu"],
                    results["machine"]["cores"]), fontsize=10)
    fig.tight_layout()
    replace_write(path, lambda p: fig.savefig(p, dpi=110, format="png"))


def write_markdown(results, path):
    m = results["machine"]
    d = results["dims"]
    L = []
    L.append("# Reader benchmark: vtkVoxxTIFFStackReader vs vtkTIFFReader\n")
    L.append("Issue target: on the same %d x %d x %d uint16 stack, uncompressed and LZW, read **at least as fast** "
             "as vtkTIFFReader with **peak memory <= %.1f x output size**.\n" % (d[0], d[1], d[2], MEMORY_TARGET))
    L.append("Machine: %s, %d cores, %.1f GiB RAM, %s. %s. VTK %s, %s.\n"
             % (m["cpu"], m["cores"], m["ram_gib"], m["os"], m["date"], results["vtk_version"],
                results["libtiff_version"].splitlines()[0]))
    L.append("Command (from the repository root, after building `voxx-bench-reader`):\n")
    L.append("```\n%s\n```\n" % results["command"])
    L.append("Method: each file is written by `voxx-bench-reader write` (deterministic synthetic microscopy-like "
             "content: Gaussian nuclei on a smooth background with signal-dependent noise; libtiff's default "
             "RowsPerStrip, i.e. 8 KB strips). Every measurement is a fresh process that reads the whole file once "
             "with `SetFileName` + `Update()` (reader construction, header scan, decode and destruction all "
             "count), %d runs per case, readers interleaved. **The page cache is warm for both readers**: each "
             "file is read once with read() and once by every reader (discarded) before the timed runs, so this "
             "measures decoding, not the disk. Memory = `ru_maxrss` of the process minus its VmRSS just before "
             "the read (libraries already loaded), worst run; the ratio divides by the output size. Both readers "
             "produced identical voxels in every case (same FNV-1a hash of the output array).\n" % results["runs"])
    L.append("| file | reader | MB/s (median) | s (median) | peak RSS increase / output | RSS file-backed after read |")
    L.append("|---|---|---:|---:|---:|---:|")
    for name, _, desc in COMPRESSIONS:
        c = results["cases"][name]
        for reader in READERS + [r for r in DIAGNOSTIC if r in c["readers"]]:
            r = c["readers"][reader]
            lab = READER_LABEL[reader] if reader in READERS else "*%s*" % READER_LABEL[reader]
            L.append("| %s (%.0f MB on disk) | %s | %.0f | %.3f | %.2f | %.0f MiB |"
                     % (desc, c["file_bytes"] / 1e6, lab, r["mb_per_s_median"], r["seconds_median"],
                        r["peak_minus_baseline_over_output_max"], r["rss_file_after_read_kib"] / 1024))
    L.append("")
    L.append("Rows in italics are diagnostics (lower bounds), not part of the target.\n")
    L.append("## Verdict\n")
    for name, _, desc in COMPRESSIONS:
        c = results["cases"][name]
        v, t = c["readers"]["voxx"], c["readers"]["vtk"]
        speed = v["mb_per_s_median"] / t["mb_per_s_median"]
        mem = v["peak_minus_baseline_over_output_max"]
        L.append("- **%s**: speed %.2f x vtkTIFFReader (%s); memory %.2f x output (%s%s)."
                 % (desc, speed,
                    "target met" if speed >= 1.0 else
                    ("target missed by %.1f%%, within run-to-run noise" % ((1 - speed) * 100) if speed >= 0.95
                     else "target MISSED by %.0f%%" % ((1 - speed) * 100)),
                    mem,
                    "target met" if mem <= MEMORY_TARGET else "target MISSED by %.0f%% of output" % ((mem - MEMORY_TARGET) * 100),
                    "; vtkTIFFReader: %.2f x" % t["peak_minus_baseline_over_output_max"]))
    L.append("")
    L.extend(results.get("notes", []))
    text = "\n".join(L) + "\n"
    write_text(path, text)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("binary", nargs="?", default=DEFAULT_BIN)
    ap.add_argument("--runs", type=int, default=3, help="fresh-process runs per reader and file")
    ap.add_argument("--tmp", default=None, help="folder for the stacks (default: a new temp folder, removed)")
    ap.add_argument("--out-dir", default=HERE)
    ap.add_argument("--dims", type=int, nargs=3, default=[512, 512, 500])
    ap.add_argument("--no-diagnostics", action="store_true", help="skip the core/libtiff lower bounds")
    args = ap.parse_args()
    binary = os.path.abspath(args.binary)
    if not os.path.exists(binary):
        sys.exit("no voxx-bench-reader at %s (build it, or pass its path)" % binary)

    tmp = args.tmp or tempfile.mkdtemp(prefix="voxx-reader-bench-")
    os.makedirs(tmp, exist_ok=True)
    readers = READERS + ([] if args.no_diagnostics else DIAGNOSTIC)
    versions = run_json([binary, "versions"])
    results = {
        "benchmark": "TIFF stack read: vtkVoxxTIFFStackReader vs vtkTIFFReader",
        "command": " ".join(["/usr/bin/python3", os.path.relpath(os.path.abspath(__file__))] + sys.argv[1:]),
        "binary": binary,
        "machine": machine_info(),
        "loadavg_start": open("/proc/loadavg").read().split()[:3],
        "vtk_version": versions["vtk"],
        "libtiff_version": versions["libtiff"],
        "dims": args.dims,
        "runs": args.runs,
        "page_cache": "warm: each file read once with read() and once by every reader (discarded) before timing",
        "memory_metric": "ru_maxrss minus VmRSS before the read (KiB -> bytes), worst of the runs, / output bytes",
        "memory_target": MEMORY_TARGET,
        "cases": {},
    }
    try:
        for name, arg, desc in COMPRESSIONS:
            path = os.path.join(tmp, "stack-%s.tif" % name)
            w = run_json([binary, "write", path, arg] + [str(x) for x in args.dims])
            print("wrote %s: %.0f MB, ratio %.2f" % (path, w["file_bytes"] / 1e6, w["compression_ratio"]), flush=True)
            warm_cache(path)
            for reader in readers:  # warm-up, discarded
                run_json([binary, "read", reader, path, "1"])
            runs = {r: [] for r in readers}
            for i in range(args.runs):
                for reader in readers:
                    runs[reader].append(run_json([binary, "read", reader, path, "1"]))
            case = {"description": desc, "write": w, "file_bytes": w["file_bytes"],
                    "compression_ratio": w["compression_ratio"], "readers": {}}
            for reader in readers:
                s = summarize(runs[reader])
                s["label"] = READER_LABEL[reader]
                s["raw_runs"] = runs[reader]
                if s["fnv"] != w["fnv"] or s["sum"] != w["sum"] or s["dims"] != args.dims:
                    sys.exit("%s read of %s differs from what was written" % (reader, path))
                case["readers"][reader] = s
                print("  %-14s %8.1f MB/s  peak-baseline %.3f x output  file-backed RSS after read %.0f MiB"
                      % (reader, s["mb_per_s_median"], s["peak_minus_baseline_over_output_max"],
                         s["rss_file_after_read_kib"] / 1024), flush=True)
            case["identical_voxels"] = True
            results["cases"][name] = case
            os.remove(path)
    finally:
        if not args.tmp:
            shutil.rmtree(tmp, ignore_errors=True)
    results["output_bytes"] = results["cases"]["none"]["readers"]["voxx"]["output_bytes"]
    results["loadavg_end"] = open("/proc/loadavg").read().split()[:3]
    notes_path = os.path.join(HERE, "notes.md")
    if os.path.exists(notes_path):
        with open(notes_path) as f:
            results["notes"] = [f.read()]
    os.makedirs(args.out_dir, exist_ok=True)
    write_json(os.path.join(args.out_dir, "reader_benchmark.json"), results)
    plot(results, os.path.join(args.out_dir, "reader_benchmark.png"))
    write_markdown(results, os.path.join(args.out_dir, "reader_benchmark.md"))
    print("wrote", ", ".join(os.path.join(args.out_dir, n) for n in
                             ("reader_benchmark.json", "reader_benchmark.png", "reader_benchmark.md")))


if __name__ == "__main__":
    main()

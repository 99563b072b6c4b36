#!/usr/bin/python3
"""Distributed benchmark: the MPI test's pipeline (Testing/MPI/mpi_pipeline.py) on 1 and 2 ranks.

Reader -> Voxx Convolution (Gaussian sigma 1 voxel) -> Voxx Topological Map Segmenter, and Voxx
Ray Cast renders (Alpha, Maximum, Mean) of the stack, timed per stage on rank 0 (each stage is
collective, so that is the wall time of all ranks). Same stack, same machine, one run.
Configurations use the same cores: 1 rank x C threads against C ranks x 1 thread (and 1 x 1),
C = the machine's cores (2 here).

Results beside this script (or --out-dir): mpi_benchmark.json, mpi_benchmark.md, mpi_ranks.png.

Usage (after `source build/env.sh`):
  /usr/bin/python3 run_mpi_benchmark.py [--size 256 256 96] [--repeats 2] [--out-dir DIR]
  /usr/bin/python3 run_mpi_benchmark.py --replot
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from benchinfo import machine_info, replace_write, write_json, write_text  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
PIPELINE = os.path.join(ROOT, "Testing", "MPI", "mpi_pipeline.py")
sys.path.insert(0, os.path.join(ROOT, "Testing", "MPI"))
from mpi_data import make_stack  # noqa: E402
STAGES = [("reader_s", "read"), ("convolution_s", "Gaussian"), ("segmenter_s", "segment"),
          ("render_Alpha_s", "render Alpha"), ("render_Maximum_s", "render Maximum"),
          ("render_Mean_s", "render Mean")]


def run(stack, ranks, threads, out):
    cmd = [shutil.which("pvbatch"), "--force-offscreen-rendering", PIPELINE, stack, out]
    if ranks > 1:
        cmd = [shutil.which("mpiexec"), "--oversubscribe", "-n", str(ranks)] + cmd
        if os.geteuid() == 0:
            cmd.insert(1, "--allow-run-as-root")
    if not os.environ.get("DISPLAY"):
        cmd = ["xvfb-run", "-a"] + cmd
    env = dict(os.environ, VOXX_THREADS=str(threads), OMPI_MCA_btl_vader_single_copy_mechanism="none")
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=1200)
    if r.returncode != 0:
        sys.exit("failed: %s\n%s" % (" ".join(cmd), r.stderr[-3000:]))
    with open(os.path.join(out, "times.json")) as f:
        return json.load(f), " ".join(cmd)


def plot(result, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    configs = result["configurations"]
    fig, ax = plt.subplots(figsize=(9, 4.5))
    w = 0.8 / len(configs)
    x = np.arange(len(STAGES))
    for i, c in enumerate(configs):
        ax.bar(x + i * w, [c["best_s"][k] for k, _ in STAGES], w,
               label="%d rank(s) x %d thread(s)" % (c["ranks"], c["threads_per_rank"]))
    ax.set_xticks(x + w * (len(configs) - 1) / 2)
    ax.set_xticklabels([n for _, n in STAGES])
    ax.set_yscale("log")
    ax.set_ylabel("seconds (best of %d)" % result["repeats"])
    ax.set_title("Voxx pipeline under MPI, %s, %s\n%s" % (
        "x".join(map(str, result["size"])), "2 channels uint16", result["machine"]["cpu"]),
        fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    replace_write(png, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))


def report(result):
    lines = ["# Voxx under MPI: 1 rank against 2 (one machine)", "",
             "Machine: %(cpu)s, %(cores)s cores, %(ram_gib)s GiB, %(os)s; %(date)s." % result["machine"],
             "Stack: %s voxels, 2 channels uint16 (nuclei phantom); best of %d runs per configuration."
             % ("x".join(map(str, result["size"])), result["repeats"]),
             "", "Command: `%s`" % result["command"], "",
             "| stage | " + " | ".join("%d rank x %d thr" % (c["ranks"], c["threads_per_rank"])
                                       for c in result["configurations"]) + " |",
             "|---" * (1 + len(result["configurations"])) + "|"]
    for k, name in STAGES:
        lines.append("| %s | " % name + " | ".join("%.3f s" % c["best_s"][k]
                                                  for c in result["configurations"]) + " |")
    lines += ["", "![stages](mpi_ranks.png)", ""]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, nargs=3, default=[256, 256, 96])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out-dir", default=HERE)
    ap.add_argument("--replot", action="store_true")
    a = ap.parse_args()
    js = os.path.join(a.out_dir, "mpi_benchmark.json")
    if a.replot:
        with open(js) as f:
            result = json.load(f)
    else:
        cores = os.cpu_count() or 2
        work = tempfile.mkdtemp(prefix="voxx_mpi_bench_")
        stack = os.path.join(work, "stack.tif")
        make_stack(stack, a.size, nuclei=40)
        result = {"machine": machine_info(), "size": a.size, "repeats": a.repeats,
                  "command": "/usr/bin/python3 Documentation/benchmarks/mpi/run_mpi_benchmark.py "
                             "--size %d %d %d --repeats %d" % (tuple(a.size) + (a.repeats,)),
                  "configurations": []}
        for ranks, threads in ((1, 1), (1, cores), (cores, 1)):
            runs = []
            for rep in range(a.repeats):
                t, cmd = run(stack, ranks, threads, os.path.join(work, "r%d_t%d_%d" % (ranks, threads, rep)))
                runs.append(t)
                print(ranks, threads, rep, json.dumps(t), flush=True)
            best = {k: min(r[k] for r in runs) for k, _ in STAGES}
            result["configurations"].append({"ranks": ranks, "threads_per_rank": threads,
                                             "pipeline_command": cmd, "runs": runs, "best_s": best})
        shutil.rmtree(work, ignore_errors=True)
        write_json(js, result)
    plot(result, os.path.join(a.out_dir, "mpi_ranks.png"))
    write_text(os.path.join(a.out_dir, "mpi_benchmark.md"), report(result))
    print(report(result))


if __name__ == "__main__":
    main()

"""The README's main job, rendering part: voxx-stack renders the built-in sample with each blend
mode into PNGs and writes an orbit movie (MP4 through ffmpeg when it is on PATH, else AVI through
vtkFFMPEGWriter), whose container matches its name. Needs a display (run under Xvfb: the name
test_raycast_* registers it so)."""
import os
import shutil
import struct
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voxx_testing import skip, temp_dir  # noqa: E402

if not os.environ.get("DISPLAY"):
    skip("no X display (run under xvfb-run)")

from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
from vtkmodules.vtkIOImage import vtkPNGReader  # noqa: E402

exe = os.path.join(os.environ["VOXX_BIN_DIR"], "voxx-stack")
ffmpeg = shutil.which("ffmpeg")
ffprobe = shutil.which("ffprobe")
SIZE, FRAMES = 256, 12


def run(*args):
    out = subprocess.run([exe, *args], capture_output=True, text=True)
    print(out.stdout, out.stderr)
    assert out.returncode == 0, out.returncode
    return out.stdout


def png(path):
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    w, h, _ = r.GetOutput().GetDimensions()
    a = vtk_to_numpy(r.GetOutput().GetPointData().GetScalars())
    return a.reshape(h, w, -1)


def avi_frames(path):
    """Counts the video chunks ('00dc'/'00db') inside the AVI's 'movi' list (not its index)."""
    data = open(path, "rb").read()
    assert data[:4] == b"RIFF" and data[8:12] == b"AVI ", data[:12]

    def walk(start, end):
        n, p = 0, start
        while p + 8 <= end:
            cid, size = data[p:p + 4], struct.unpack("<I", data[p + 4:p + 8])[0]
            if cid == b"LIST" and data[p + 8:p + 12] == b"movi":
                n += sum(1 for _ in chunks(p + 12, p + 8 + size))
            elif cid == b"LIST":
                n += walk(p + 12, p + 8 + size)
            p += 8 + size + (size & 1)
        return n

    def chunks(start, end):
        p = start
        while p + 8 <= end:
            cid, size = data[p:p + 4], struct.unpack("<I", data[p + 4:p + 8])[0]
            if cid[2:] in (b"dc", b"db"):
                yield cid
            elif cid == b"LIST":  # 'rec ' lists
                yield from chunks(p + 12, p + 8 + size)
            p += 8 + size + (size & 1)

    return walk(12, len(data))


def probe(path):
    """(codec, frames) of the first video stream, by decoding it."""
    out = subprocess.run([ffprobe, "-v", "error", "-count_frames", "-select_streams", "v:0",
                          "-show_entries", "stream=codec_name,nb_read_frames", "-of", "csv=p=0",
                          path], capture_output=True, text=True, check=True).stdout.strip()
    codec, frames = out.split(",")
    return codec, int(frames)


def check_movie(path, container, frames):
    head = open(path, "rb").read(12)
    if container == "avi":
        assert head[:4] == b"RIFF" and head[8:12] == b"AVI ", head
        assert avi_frames(path) == frames, avi_frames(path)
    else:
        assert head[4:8] == b"ftyp", head
    if ffprobe:
        codec, n = probe(path)
        assert codec == ("h264" if container == "mp4" else "mjpeg"), codec
        assert n == frames, n


def no_part_files(d):
    assert not [f for f in os.listdir(d) if ".part" in f], os.listdir(d)


# Every blend mode, the movie in the container the machine can write.
d = temp_dir("raycast_mainjob")
stdout = run("--out", d, "--size", str(SIZE), "--frames", str(FRAMES))
for f in ("summary.json", "stack.vti", "sample_stack.tif"):
    assert os.path.isfile(os.path.join(d, f)), f
images = {}
for blend in ("composite", "maximum", "average"):
    path = os.path.join(d, "render_%s.png" % blend)
    assert path in stdout, (path, stdout)
    im = png(path)
    assert im.shape == (SIZE, SIZE, 3), im.shape
    lit = (im.max(axis=2) > 20).mean()
    assert 0.05 < lit < 0.95, (blend, lit)  # the nuclei, on a black background
    images[blend] = im.astype(float)
assert "s per frame" in stdout
for a in images:
    for b in images:
        if a < b:
            assert np.abs(images[a] - images[b]).mean() > 2, (a, b)
assert images["maximum"].mean() > 1.5 * images["average"].mean(), (
    images["maximum"].mean(), images["average"].mean())
container = "mp4" if ffmpeg else "avi"
movies = sorted(f for f in os.listdir(d) if f.startswith("orbit."))
assert movies == ["orbit." + container], movies
movie = os.path.join(d, movies[0])
assert movie in stdout
check_movie(movie, container, FRAMES)
no_part_files(d)

# AVI through vtkFFMPEGWriter whatever the machine has; one blend mode; the MIP equals the one above.
d2 = temp_dir("raycast_mainjob_avi")
run("--out", d2, "--size", str(SIZE), "--frames", str(FRAMES), "--blend", "maximum",
    "--movie", "avi")
pngs = sorted(f for f in os.listdir(d2) if f.endswith(".png"))
assert pngs == ["render_maximum.png"], pngs
assert np.array_equal(png(os.path.join(d2, "render_maximum.png")), images["maximum"].astype(np.uint8))
check_movie(os.path.join(d2, "orbit.avi"), "avi", FRAMES)
assert not os.path.exists(os.path.join(d2, "orbit.mp4"))
no_part_files(d2)

# --frames 0: images only (and --segment-channel none: no region files).
d3 = temp_dir("raycast_mainjob_nomovie")
run(os.path.join(d, "sample_stack.tif"), "--out", d3, "--size", "64", "--frames", "0",
    "--blend", "composite", "--segment-channel", "none")
assert sorted(os.listdir(d3)) == ["render_composite.png", "stack.vti", "summary.json"], os.listdir(d3)

# No display: a clear error and a non-zero exit, the reading and segmentation outputs still
# written.
d4 = temp_dir("raycast_mainjob_nodisplay")
env = dict(os.environ)
env.pop("DISPLAY")
out = subprocess.run([exe, os.path.join(d, "sample_stack.tif"), "--out", d4], env=env,
                     capture_output=True, text=True)
print(out.stdout, out.stderr)
assert out.returncode != 0 and "xvfb-run" in out.stderr and "--no-render" in out.stderr, out.stderr
assert sorted(os.listdir(d4)) == ["regions.csv", "regions.vti", "stack.vti", "summary.json"], \
    os.listdir(d4)

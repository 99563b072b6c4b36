"""The malformed-input corpus, across modules: each bad input runs in a child process under a
memory limit (address space, RLIMIT_AS) and a time limit, and must end with a clear error and an
empty output: never a crash, a hang, a silent wrong answer or an allocation past the limit; the
input files stay byte for byte as they were.

TIFFs (made here from valid files written by tifffile, then damaged): empty, not a TIFF,
truncated, corrupt Deflate strips, an IFD that points to itself, a first IFD beyond the end, strip
offsets beyond the end, a lying ImageWidth (2^31 - 1) and ImageLength (10^9), a BitsPerSample of
0 and of 13, mixed page sizes, a huge ImageJ "images=" count, a folder holding one good and one
corrupt file. Convolution settings: even, zero and enormous kernel sizes, an empty and a NaN
custom kernel, sigma 0, NaN and 1e300, a radius factor of -1.
"""
import hashlib
import os
import resource
import struct
import subprocess
import sys

import numpy as np
import tifffile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voxx_testing import temp_dir  # noqa: E402

LIMIT = 3 << 30  # address space of each child, bytes (VTK + Python alone take ~1.2 GiB)
TIMEOUT = 60


def child_read(paths):
    from vtkmodules.vtkCommonCore import vtkOutputWindow
    from voxx import vtkVoxxTIFFStackReader

    vtkOutputWindow.GetInstance().SetDisplayModeToAlwaysStdErr()
    r = vtkVoxxTIFFStackReader()
    for p in paths:
        r.AddFileName(p)
    r.SetMemoryLimitMiB(512)
    r.Update()
    n = r.GetOutput().GetNumberOfPoints()
    print("POINTS", n, "ERRORCODE", r.GetErrorCode())


def child_convolve(setting):
    from vtkmodules.vtkCommonCore import vtkOutputWindow
    from vtkmodules.vtkImagingCore import vtkRTAnalyticSource
    from voxx import vtkVoxxConvolution

    vtkOutputWindow.GetInstance().SetDisplayModeToAlwaysStdErr()
    src = vtkRTAnalyticSource()
    src.SetWholeExtent(0, 31, 0, 31, 0, 15)
    f = vtkVoxxConvolution()
    f.SetInputConnection(src.GetOutputPort())
    name, value = setting.split("=", 1)
    if name == "KernelSize":
        f.SetKernelTypeToBox()
        f.SetKernelSize(*[int(v) for v in value.split(",")])
    elif name == "Custom":
        f.SetKernelTypeToCustom()
        coeffs = [float(v) for v in value.split(",")] if value else []
        f.SetKernel(len(coeffs) or 3, 1, 1, coeffs)
    elif name == "Sigma":
        f.SetStandardDeviation(*[float(v) for v in value.split(",")])
    elif name == "RadiusFactor":
        f.SetRadiusFactor(float(value))
    f.Update()
    print("POINTS", f.GetOutput().GetNumberOfPoints())


if len(sys.argv) > 1 and sys.argv[1] == "child":
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT, LIMIT))
    if sys.argv[2] == "read":
        child_read(sys.argv[3:])
    else:
        child_convolve(sys.argv[3])
    sys.exit(0)


def sha(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def run_child(*args):
    try:
        p = subprocess.run([sys.executable, os.path.abspath(__file__), "child", *args],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        return None, "", "timed out after %d s" % TIMEOUT
    return p.returncode, p.stdout, p.stderr


d = temp_dir("malformed")
rng = np.random.default_rng(5)
good = os.path.join(d, "good.tif")
tifffile.imwrite(good, rng.integers(0, 4000, (4, 40, 50), dtype=np.uint16),
                 photometric="minisblack")
lzw = os.path.join(d, "good_deflate.tif")
tifffile.imwrite(lzw, rng.integers(0, 4000, (3, 40, 50), dtype=np.uint16),
                 photometric="minisblack", compression="zlib", rowsperstrip=8)
raw = open(good, "rb").read()


def ifd_entries(data):
    """(offset of the entry, tag, type, count, value) of the first IFD of a little-endian TIFF."""
    off = struct.unpack_from("<I", data, 4)[0]
    n = struct.unpack_from("<H", data, off)[0]
    out = []
    for i in range(n):
        e = off + 2 + 12 * i
        tag, typ, count, value = struct.unpack_from("<HHII", data, e)
        out.append((e, tag, typ, count, value))
    return out


def patched(data, tag, value):
    b = bytearray(data)
    for e, t, typ, count, _ in ifd_entries(data):
        if t == tag:
            if typ == 3:  # SHORT: the value sits in the first two bytes
                struct.pack_into("<HH", b, e + 8, value & 0xFFFF, 0)
            else:
                struct.pack_into("<I", b, e + 8, value)
            return bytes(b)
    raise KeyError(tag)


cases = {}  # name -> (list of files, required words in the error)


def case(name, data, *words):
    p = os.path.join(d, name + ".tif")
    with open(p, "wb") as f:
        f.write(data)
    cases[name] = ([p], words)


case("empty", b"", "not a TIFF")
case("not_a_tiff", b"\x89PNG\r\n\x1a\n" + bytes(100), "not a TIFF")
case("truncated", raw[: len(raw) * 6 // 10], "beyond the end")
lz = bytearray(open(lzw, "rb").read())
for i in range(200, len(lz) - 400, 7):
    lz[i] ^= 0x5A
case("corrupt_deflate_strips", bytes(lz))
first = struct.unpack_from("<I", raw, 4)[0]
n0 = struct.unpack_from("<H", raw, first)[0]
loop = bytearray(raw)
struct.pack_into("<I", loop, first + 2 + 12 * n0, first)  # next-IFD pointer -> itself
case("ifd_loop", bytes(loop), "loops")
case("first_ifd_beyond_end", raw[:4] + struct.pack("<I", len(raw) + 4096) + raw[8:])
case("strip_offsets_beyond_end", patched(raw, 273, len(raw) + 1000))
case("width_2e31", patched(raw, 256, 2**31 - 1))
case("height_1e9", patched(raw, 257, 10**9))
case("bits_0", patched(raw, 258, 0))
case("bits_13", patched(raw, 258, 13), "13 bit", "supported")
mixed = os.path.join(d, "mixed_pages.tif")
with tifffile.TiffWriter(mixed) as w:
    w.write(np.zeros((30, 40), np.uint16), photometric="minisblack")
    w.write(np.zeros((31, 40), np.uint16), photometric="minisblack")
cases["mixed_pages"] = ([mixed], ("40x31", "same size"))
ij = os.path.join(d, "imagej_lies.tif")
tifffile.imwrite(ij, np.zeros((10, 20, 20), np.uint16), imagej=True)
data = open(ij, "rb").read()
assert b"images=10" in data
case("imagej_images_lie", data.replace(b"images=10", b"images=99"), "images=99")
cases["folder_one_corrupt"] = ([good, os.path.join(d, "truncated.tif")], ())

before = {p: sha(p) for files, _ in cases.values() for p in files}
failures = []
for name, (files, words) in cases.items():
    rc, out, err = run_child("read", *files)
    ok = rc == 0 and "POINTS 0 " in out and "ERROR" in err.upper()
    named = any(os.path.basename(p) in err for p in files) and all(w in err for w in words)
    if not ok or not named:
        failures.append("%s: rc=%s out=%r err=%s" % (name, rc, out.strip(), err.strip()[-600:]))
    else:
        line = [l for l in err.splitlines() if os.path.basename(files[-1]) in l or "rror" in l]
        print("%-26s ok: %s" % (name, (line[0] if line else "")[-150:]))
for p, h in before.items():
    if sha(p) != h:
        failures.append("%s was modified by reading it" % p)

# Inputs that declare far more pixels than they hold (kept from fuzzing, Testing/Data/Fuzz/slow):
# the work grows with the declared size, not with the file, so they must finish well inside the
# time limit and under the memory limit, with a clean exit (an image or an error).
root = os.environ.get("VOXX_SOURCE_DIR") or os.path.join(os.path.dirname(__file__), "..", "..")
for p in sorted(os.listdir(os.path.join(root, "Testing", "Data", "Fuzz", "slow"))):
    path = os.path.join(root, "Testing", "Data", "Fuzz", "slow", p)
    h = sha(path)
    rc, out, err = run_child("read", path)
    if rc != 0 or "POINTS" not in out or sha(path) != h:
        failures.append("%s: rc=%s out=%r err=%s" % (p, rc, out.strip(), err.strip()[-400:]))
    else:
        print("%-40s ok: %s" % (p, out.strip()))

for setting in ("KernelSize=4,3,3", "KernelSize=0,3,3", "KernelSize=1000001,3,3", "Custom=",
                "Custom=1,nan,1", "Sigma=0,1,1", "Sigma=nan,1,1", "Sigma=1e300,1,1",
                "RadiusFactor=-1"):
    rc, out, err = run_child("convolve", setting)
    if not (rc == 0 and "POINTS 0" in out and "vtkVoxxConvolution" in err):
        failures.append("convolution %s: rc=%s out=%r err=%s" % (setting, rc, out.strip(),
                                                                  err.strip()[-400:]))
    else:
        print("convolution %-22s ok" % setting)

if failures:
    print("\n".join(failures))
    sys.exit(1)
print("ok:", len(cases), "malformed TIFF cases and 9 bad convolution settings")

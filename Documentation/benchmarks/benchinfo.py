"""Shared by the benchmark drivers: a description of the machine a run was measured on."""
import datetime
import json
import os
import platform


def machine_info():
    cpu = "unknown"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    mem_kib = 0
    with open("/proc/meminfo") as f:
        for line in f:
            if line.startswith("MemTotal:"):
                mem_kib = int(line.split()[1])
    os_name = platform.platform()
    try:
        with open("/etc/os-release") as f:
            kv = dict(l.rstrip("\n").split("=", 1) for l in f if "=" in l)
        os_name = kv.get("PRETTY_NAME", os_name).strip('"') + " (kernel " + platform.release() + ")"
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "ram_gib": round(mem_kib / 1024 / 1024, 1),
            "os": os_name, "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds")}


def replace_write(path, write):
    """Calls write(tmp) for a temporary name beside `path`, then renames it into place, so that a
    failure never leaves a half-written result (the old one stays)."""
    tmp = "%s.tmp%d" % (path, os.getpid())
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _write_with(text_fn):
    def write(tmp):
        with open(tmp, "w") as f:
            text_fn(f)
    return write


def write_text(path, text):
    """A text file, written to a temporary name and renamed into place."""
    replace_write(path, _write_with(lambda f: f.write(text)))


def write_json(path, obj):
    """A JSON file (indent 1), written to a temporary name and renamed into place."""
    replace_write(path, _write_with(lambda f: json.dump(obj, f, indent=1)))

"""Shared by the benchmark drivers: a description of the machine a run was measured on."""
import datetime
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

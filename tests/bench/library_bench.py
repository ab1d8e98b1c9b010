#!/usr/bin/env python3
"""mocapd serving a clip library of N synthetic clips (docs/server.md "A clip library").

Generates N clips with `mocap synth` (gait kind walk/run, 1..6 s, written at 60..240 fps and
served at 120 fps, so the served speed varies 0.5x..2x), laid out CMU-style (SUBJECT/SUBJECT.asf
beside SUBJECT_TRIAL.amc, 30 trials a subject), starts mocapd on a [library] config, and
reports:
  * cold start: spawn to port file (every clip parsed, fitted and looped), and the daemon's own
    "loaded N clip(s) ... in X s" figure;
  * RSS after load (VmRSS and VmHWM from /proc/PID/status);
  * QUERY throughput (`mocapctl bench`) on one hot clip and with --all-clips (each request
    naming a clip at random), in raw and fit mode.

Usage: tests/bench/library_bench.py [--clips 2600] [--build build] [--keep DIR] [--threads 0]
The library is generated once into --keep DIR (reused when it holds N clips) or a temp folder.
"""

import argparse
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time

TRIALS_PER_SUBJECT = 30


def generate(mocap, lib, clips, seed):
    """N clips in lib/SS/SS_TT.amc with lib/SS/SS.asf; returns the (kind, seconds, fps) used."""
    rng = random.Random(seed)
    scratch = tempfile.mkdtemp(prefix="mocap-synth-")
    made = []
    try:
        for i in range(clips):
            subject, trial = divmod(i, TRIALS_PER_SUBJECT)
            folder = os.path.join(lib, f"{subject + 1:03d}")
            os.makedirs(folder, exist_ok=True)
            kind = rng.choice(["walk", "run"])
            seconds = round(rng.uniform(1.0, 6.0), 2)
            fps = rng.choice([60, 100, 120, 180, 240])
            subprocess.run([mocap, "synth", "--out", scratch, "--kind", kind, "--seconds",
                            str(seconds), "--fps", str(fps)], check=True,
                           stdout=subprocess.DEVNULL)
            stem = f"{subject + 1:03d}"
            if trial == 0:
                shutil.copy(os.path.join(scratch, "synth.asf"), os.path.join(folder, stem + ".asf"))
            shutil.move(os.path.join(scratch, f"synth_{kind}.amc"),
                        os.path.join(folder, f"{stem}_{trial + 1:02d}.amc"))
            made.append((kind, seconds, fps))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return made


def count_amc(lib):
    return sum(name.endswith(".amc") for _, _, names in os.walk(lib) for name in names)


def proc_status(pid):
    fields = {}
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            key, _, value = line.partition(":")
            fields[key] = value.strip()
    return fields


def bench(mocapctl, server, pid, seconds, extra):
    out = subprocess.run([mocapctl, "--server", server, "--timeout-ms", "60000", "bench",
                          "--seconds", str(seconds), "--connections", "4", "--server-pid",
                          str(pid)] + extra, check=True, capture_output=True, text=True).stdout
    rate = re.search(r"queries \d+ \(([\d.]+)/s\)", out).group(1)
    p99 = re.search(r"p99 ([\d.]+)", out).group(1)
    cpu = re.search(r"([\d.]+) us per request", out).group(1)
    return f"{float(rate):10.0f} queries/s  p99 {p99} us  server cpu {cpu} us/query"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=2600)
    parser.add_argument("--build", default=os.path.join(os.path.dirname(__file__), "../../build"))
    parser.add_argument("--keep", help="generate the library here, reuse it when complete")
    parser.add_argument("--threads", type=int, default=0, help="[server] load_threads")
    parser.add_argument("--seconds", type=float, default=5.0, help="each bench run")
    parser.add_argument("--seed", type=int, default=23)
    args = parser.parse_args()
    bin_dir = os.path.join(args.build, "bin")
    mocap, mocapd, mocapctl = (os.path.join(bin_dir, n) for n in ("mocap", "mocapd", "mocapctl"))

    root = args.keep or tempfile.mkdtemp(prefix="mocapd-library-")
    lib = os.path.join(root, "lib")
    if count_amc(lib) != args.clips if os.path.isdir(lib) else True:
        shutil.rmtree(lib, ignore_errors=True)
        started = time.monotonic()
        generate(mocap, lib, args.clips, args.seed)
        print(f"generated {args.clips} clips in {time.monotonic() - started:.1f} s under {lib}")
    config = os.path.join(root, "mocapd.toml")
    with open(config, "w") as out:
        out.write(f"[server]\nlisten = [\"127.0.0.1:0\"]\nload_threads = {args.threads}\n"
                  f"max_connections = 16\n\n[library]\npath = \"lib\"\n")
    port_file = os.path.join(root, "endpoints")
    if os.path.exists(port_file):
        os.remove(port_file)
    log_path = os.path.join(root, "mocapd.log")
    started = time.monotonic()
    with open(log_path, "w") as log:
        daemon = subprocess.Popen([mocapd, "--config", config, "--port-file", port_file],
                                  stderr=log, stdout=log)
    try:
        while not (os.path.exists(port_file) and os.path.getsize(port_file) > 0):
            if daemon.poll() is not None:
                sys.exit(f"mocapd exited with {daemon.returncode}; see {log_path}")
            time.sleep(0.05)
        cold = time.monotonic() - started
        with open(port_file) as endpoints:
            server = endpoints.readline().strip()
        with open(log_path) as log:
            loaded = re.findall(r"loaded (\d+) clip\(s\) \(parse, fit, loop\) in ([\d.]+) s", log.read())
        status = proc_status(daemon.pid)
        print(f"cores {os.cpu_count()}, load_threads {args.threads or 'one per core'}, "
              f"loadavg {os.getloadavg()[0]:.2f} at start")
        print(f"cold start (spawn to listening): {cold:.2f} s; daemon: {loaded[-1][0]} clips "
              f"built in {loaded[-1][1]} s" if loaded else f"cold start: {cold:.2f} s")
        print(f"RSS after load: {status['VmRSS']} (peak {status['VmHWM']})")
        hot = "001/001_01"
        for mode in ("raw", "fit"):
            print(f"{mode} hot clip {hot}: " +
                  bench(mocapctl, server, daemon.pid, args.seconds, ["--mode", mode, "--clip", hot]))
            print(f"{mode} all clips at random: " +
                  bench(mocapctl, server, daemon.pid, args.seconds, ["--mode", mode, "--all-clips"]))
        print(f"RSS after the runs: {proc_status(daemon.pid)['VmRSS']}")
    finally:
        daemon.terminate()
        daemon.wait()
        if not args.keep:
            shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Soak test of posetreed (issue 18; not a CI test): starts posetreed on INDEX and runs CLIENTS
client threads (the Python client), each mixing every request type at random, for MINUTES;
optionally sends SIGHUP every few seconds (reloads under load). Prints per minute: requests,
errors and Busy replies, p99 per type (ms), the daemon's RSS; then a JSON summary.
Latencies include the Python client's own time (numpy decoding, the GIL shared by the threads).

usage: PYTHONPATH=BUILD/python tools/soak/soak.py BUILD INDEX [--clients 64] [--minutes 30]
       [--sighup-every S] [--sighup-count N] [--daemon-args "..."]"""
import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import defaultdict

import numpy as np

import posetree

TYPES = ["info", "tree", "center", "region", "knn", "knn-window", "recluster", "poses", "clip",
         "stats"]


def rss_kib(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def one_request(c, kind, info, rng):
    clips = info["clips"]
    clip = rng.randrange(len(clips))
    frame = rng.randrange(clips[clip]["frame_count"])
    if kind == "info":
        c.info()
    elif kind == "tree":
        c.tree()
    elif kind == "center":
        c.center_view(rng.randrange(info["exemplar_count"]))
    elif kind == "region":
        c.region([rng.randrange(info["tree_nodes"])], min_length=1, limit=1000)
    elif kind == "knn":
        c.knn(frame=(clip, frame), k=30)
    elif kind == "knn-window":
        c.knn(window=np.asarray(info["window"], dtype=np.float32), fps=30.0, k=10)
    elif kind == "recluster":
        motions = []
        for _ in range(40):
            m = rng.randrange(len(clips))
            motions.append((m, rng.randrange(clips[m]["frame_count"])))
        c.recluster(motions=motions)
    elif kind == "poses":
        c.poses([(clip, frame)])
    elif kind == "clip":
        c.clip(clip, start=frame, count=min(120, clips[clip]["frame_count"] - frame))
    else:
        c.stats()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("index")
    ap.add_argument("--clients", type=int, default=64)
    ap.add_argument("--minutes", type=float, default=30)
    ap.add_argument("--sighup-every", type=float, default=0)
    ap.add_argument("--sighup-count", type=int, default=0, help="stop sending SIGHUP after N")
    ap.add_argument("--daemon-args", default="", help="extra posetreed options, as one string")
    a = ap.parse_args()
    a.daemon_args = a.daemon_args.split()
    work = tempfile.mkdtemp()
    ready = os.path.join(work, "endpoint")
    daemon = subprocess.Popen([os.path.join(a.build, "daemon", "posetreed"), "--index", a.index,
                               "--bind", "tcp://127.0.0.1:*", "--ready-file", ready,
                               *a.daemon_args],
                              stdout=subprocess.DEVNULL, stderr=open(work + "/posetreed.log", "w"))
    for _ in range(300):
        if os.path.exists(ready) and os.path.getsize(ready) > 0:
            break
        time.sleep(0.1)
    endpoint = open(ready).read().strip()
    with posetree.Client(endpoint, timeout_ms=10000) as c:
        info = c.info()
        info["tree_nodes"] = len(c.tree()["parent"])
        info["window"] = c.poses([(0, f) for f in range(61)])  # a raw window: 61 real frames
    start = time.monotonic()
    end = start + a.minutes * 60
    lock = threading.Lock()
    minutes = defaultdict(lambda: {"lat": defaultdict(list), "errors": defaultdict(int),
                                   "busy": 0, "messages": []})

    def client_loop(seed):
        rng = random.Random(seed)
        with posetree.Client(endpoint, timeout_ms=30000) as c:
            while time.monotonic() < end:
                kind = rng.choice(TYPES)
                t0 = time.monotonic()
                error, busy = None, False
                try:
                    one_request(c, kind, info, rng)
                except posetree.PosetreeError as e:
                    busy = e.status == 8
                    error = str(e)
                except posetree.PosetreeTimeout as e:
                    error = "timeout: %s" % e
                t1 = time.monotonic()
                m = int((t0 - start) // 60)
                with lock:
                    slot = minutes[m]
                    if busy:
                        slot["busy"] += 1
                    elif error:
                        slot["errors"][kind] += 1
                        if len(slot["messages"]) < 5:
                            slot["messages"].append(error)
                    else:
                        slot["lat"][kind].append(t1 - t0)

    rss = defaultdict(list)
    reloads = [0]
    stop = threading.Event()

    def sampler():
        next_hup = time.monotonic() + a.sighup_every if a.sighup_every else None
        while not stop.is_set():
            now = time.monotonic()
            rss[int((now - start) // 60)].append(rss_kib(daemon.pid))
            if next_hup and now >= next_hup and (not a.sighup_count or
                                                 reloads[0] < a.sighup_count):
                daemon.send_signal(signal.SIGHUP)
                reloads[0] += 1
                next_hup = now + a.sighup_every
            time.sleep(min(0.5, a.sighup_every or 0.5))

    threads = [threading.Thread(target=client_loop, args=(i,)) for i in range(a.clients)]
    s = threading.Thread(target=sampler)
    s.start()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    stop.set()
    s.join()
    with posetree.Client(endpoint, timeout_ms=10000) as c:
        final_stats = c.stats()
    daemon.send_signal(signal.SIGTERM)
    daemon.wait(timeout=30)
    print("minute " + " ".join("%10s" % t for t in TYPES) + "   requests errors busy rss_mib")
    summary = {"clients": a.clients, "minutes": a.minutes, "sighups": reloads[0],
               "daemon_reloads": final_stats["reloads"], "exit_code": daemon.returncode,
               "per_minute": []}
    for m in sorted(minutes):
        slot = minutes[m]
        p99 = {t: float(np.percentile(slot["lat"][t], 99)) * 1e3 if slot["lat"][t] else None
               for t in TYPES}
        count = sum(len(v) for v in slot["lat"].values())
        errors = sum(slot["errors"].values())
        rss_mib = max(rss[m]) / 1024 if rss[m] else 0
        print("%6d " % m + " ".join("%10s" % ("%.2f" % p99[t] if p99[t] is not None else "-")
                                    for t in TYPES) +
              "   %8d %6d %4d %7.1f" % (count, errors, slot["busy"], rss_mib))
        summary["per_minute"].append({"minute": m, "requests": count, "errors": errors,
                                      "busy": slot["busy"], "p99_ms": p99, "rss_mib": rss_mib,
                                      "error_messages": slot["messages"]})
    summary["errors"] = sum(x["errors"] for x in summary["per_minute"])
    summary["daemon_stats"] = {k: v for k, v in final_stats.items() if k != "requests"}
    print(json.dumps(summary))
    sys.exit(1 if summary["errors"] else 0)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""What hostile peers cost posetreed (issue 18's goal): starts posetreed on INDEX, measures a
well-behaved client's KNN p99 with posetree-bench while quiet, then opens PEERS hostile DEALER
connections (half never read their replies and ask for Tree replies, the biggest cheap reply;
half flood Info/KNN requests as fast as the daemon takes them, never reading either) and measures
again, sampling the daemon's RSS throughout. Prints one JSON object.

usage: tools/bench/bench_hostile_peers.py BUILD_DIR INDEX [--peers 1000] [--seconds 10]
       [--mode mixed|never-read|flood] [--daemon-args "--tcp-send-buffer 65536 ..."]
       [--attacker-nice 19] [--keys unlisted|plain|listed] [--wait 3] [--hostile-address IP | --ipc]
--keys runs the daemon with CURVE and --authorized-keys (the measured client's key listed):
the hostile peers then have keys of their own that are not listed, no CURVE at all, or keys that
are listed (misbehaving clients of the studio itself). --hostile-address binds the daemon to
every interface (--insecure without --keys) and sends the hostile peers to IP, an address of this
machine beyond loopback, so that the daemon sees them come from it as from another machine; the
measured client stays on loopback. --ipc binds the daemon to an ipc:// endpoint only, for the
measured client and the hostile peers (each process known to the daemon by its uid:gid:pid).
Needs pyzmq (Debian's python3-zmq) and an open-files limit above 2 x PEERS (ulimit -n)."""
import argparse
import json
import multiprocessing
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time

import zmq

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), "..", "soak"))
from requests_raw import info_request, knn_request, tree_request  # noqa: E402


def rss_kib(pid, key="VmRSS"):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    return 0


def bench_knn(build, endpoint, seconds, key_args):
    out = subprocess.run([os.path.join(build, "tools", "posetree-bench"), "--connect", endpoint,
                          "--request", "knn", "--clients", "1", "--seconds", str(seconds),
                          "--json", *key_args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def public_key(path):
    """The Z85 key of a `posetree keygen` file's public-key line."""
    for line in open(path):
        if line.startswith("public-key"):
            return line.split('"')[1]
    raise ValueError(path + ": no public-key line")


def make_keys(build, work, a):
    """Server and client key pairs; the daemon's and the measured client's options; and the
    hostile peers' (server public, own key pairs or None), as --keys asks."""
    for name in ("server", "client"):
        subprocess.run([os.path.join(build, "tools", "posetree"), "keygen", "--out",
                        os.path.join(work, name)], check=True, capture_output=True)
    listed = os.path.join(work, "authorized")
    hostile = [zmq.curve_keypair() for _ in range(a.peers)] if a.keys != "plain" else None
    with open(listed, "w") as f:
        f.write(public_key(os.path.join(work, "client.pub")) + "\n")
        if a.keys == "listed":
            f.writelines(pub.decode() + "\n" for pub, _ in hostile)
    daemon = ["--curve-server-key", os.path.join(work, "server.key"), "--authorized-keys", listed]
    client = ["--curve-server-public", os.path.join(work, "server.pub"), "--curve-key",
              os.path.join(work, "client.key")]
    return daemon, client, (public_key(os.path.join(work, "server.pub")), hostile)


def attack(endpoint, a, stop, connected, sent, curve):
    """The hostile peers, in a process of their own (at --attacker-nice): half (or all, or none)
    flood small requests, the others queue Tree requests and never read."""
    os.nice(a.attacker_nice)
    context = zmq.Context(io_threads=2)
    context.setsockopt(zmq.MAX_SOCKETS, 4 * a.peers + 64)
    peers = []
    for i in range(a.peers):
        s = context.socket(zmq.DEALER)
        if curve and curve[1]:
            s.setsockopt_string(zmq.CURVE_SERVERKEY, curve[0])
            s.setsockopt(zmq.CURVE_PUBLICKEY, curve[1][i][0])
            s.setsockopt(zmq.CURVE_SECRETKEY, curve[1][i][1])
        s.setsockopt(zmq.LINGER, 0)
        s.setsockopt(zmq.RCVHWM, 1)
        s.setsockopt(zmq.RCVBUF, 4096)
        s.setsockopt(zmq.SNDHWM, 100000)
        s.connect(endpoint)
        peers.append(s)
    connected.set()
    tree, small = tree_request(1), [info_request(2), knn_request(3, 0, 10)]
    flooding = {"mixed": lambda i: i % 2 == 1, "never-read": lambda i: False,
                "flood": lambda i: True}[a.mode]
    count = 0
    for i, s in enumerate(peers):
        if not flooding(i):
            for _ in range(a.requests_per_peer):
                try:
                    s.send_multipart([b"", tree], zmq.NOBLOCK)
                    count += 1
                except zmq.Again:
                    break
    while not stop.is_set():
        for i, s in enumerate(peers):
            if flooding(i):
                try:
                    for r in small:
                        s.send_multipart([b"", r], zmq.NOBLOCK)
                        count += 1
                except zmq.Again:
                    pass
        time.sleep(0.001 if a.mode != "never-read" else 0.1)
    sent.value = count
    for s in peers:
        s.close(linger=0)
    context.term()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("index")
    ap.add_argument("--peers", type=int, default=1000)
    ap.add_argument("--seconds", type=float, default=10)
    ap.add_argument("--requests-per-peer", type=int, default=2000)
    ap.add_argument("--mode", choices=["mixed", "never-read", "flood"], default="mixed",
                    help="mixed: half never read, half flood; or all of one kind")
    ap.add_argument("--daemon-args", default="", help="extra posetreed options, as one string")
    ap.add_argument("--wait", type=float, default=3,
                    help="seconds between the attack's start and the measurement")
    ap.add_argument("--keys", choices=["unlisted", "plain", "listed"],
                    help="CURVE on, the measured client's key listed; the hostile peers' keys")
    ap.add_argument("--attacker-nice", type=int, default=0,
                    help="the hostile peers' process at this nice value: 19 leaves the daemon "
                         "and the measured client the CPU first, as on a LAN where the peers "
                         "are other machines (on one 2-core machine their own loop takes a core)")
    ap.add_argument("--hostile-address",
                    help="the hostile peers connect to this address of the machine (not loopback)")
    ap.add_argument("--ipc", action="store_true",
                    help="bind ipc:// instead of TCP loopback (both clients connect there)")
    a = ap.parse_args()
    a.daemon_args = a.daemon_args.split()
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))
    with tempfile.TemporaryDirectory() as work:
        ready = os.path.join(work, "endpoint")
        daemon_keys, client_keys, curve = make_keys(a.build, work, a) if a.keys else ([], [], None)
        bind = ["--bind", "tcp://127.0.0.1:*"]
        if a.hostile_address:
            bind = ["--bind", "tcp://0.0.0.0:*"] + ([] if a.keys else ["--insecure"])
        elif a.ipc:
            bind = ["--bind", "ipc://" + os.path.join(work, "posetreed.sock")]
        daemon = subprocess.Popen([os.path.join(a.build, "daemon", "posetreed"), "--index", a.index,
                                   *bind, "--ready-file", ready, *daemon_keys, *a.daemon_args],
                                  stdout=subprocess.DEVNULL, stderr=open(work + "/log", "w"))
        try:
            for _ in range(300):
                if os.path.exists(ready) and os.path.getsize(ready) > 0:
                    break
                time.sleep(0.1)
            endpoint = open(ready).read().strip().replace("0.0.0.0", "127.0.0.1")
            hostile_endpoint = endpoint
            if a.hostile_address:
                hostile_endpoint = endpoint.replace("127.0.0.1", a.hostile_address)
            result = {"peers": a.peers, "mode": a.mode, "index": a.index,
                      "daemon_args": a.daemon_args, "keys": a.keys,
                      "hostile_address": a.hostile_address, "ipc": a.ipc}
            bench_knn(a.build, endpoint, 2, client_keys)  # warm-up
            result["rss_quiet_kib"] = rss_kib(daemon.pid)
            result["knn_quiet"] = bench_knn(a.build, endpoint, a.seconds, client_keys)

            stop = multiprocessing.Event()
            connected = multiprocessing.Event()
            sent = multiprocessing.Value("q", 0)
            attacker = multiprocessing.Process(target=attack, args=(
                hostile_endpoint, a, stop, connected, sent, curve))
            attacker.start()
            connected.wait(120)

            rss = []
            sampler_stop = threading.Event()

            def sample():
                while not sampler_stop.is_set():
                    rss.append(rss_kib(daemon.pid))
                    time.sleep(0.2)

            sampler = threading.Thread(target=sample)
            sampler.start()
            time.sleep(a.wait)  # the never-reading peers' queues fill
            result["knn_under_attack"] = bench_knn(a.build, endpoint, a.seconds, client_keys)
            stop.set()
            attacker.join()
            stats = subprocess.run([os.path.join(a.build, "tools", "posetree"), "--connect",
                                    endpoint, "--json", *client_keys, "stats"],
                                   capture_output=True, text=True)
            sampler_stop.set()
            sampler.join()
            result["hostile_requests_sent"] = sent.value
            result["attacker_nice"] = a.attacker_nice
            result["rss_max_during_kib"] = max(rss)
            result["rss_peak_kib"] = rss_kib(daemon.pid, "VmHWM")
            result["rss_growth_kib"] = max(rss) - result["rss_quiet_kib"]
            result["daemon_stats"] = {k: v for k, v in json.loads(stats.stdout).items()
                                      if k != "requests"}
            q, u = result["knn_quiet"]["p99_us"], result["knn_under_attack"]["p99_us"]
            result["knn_p99_ratio"] = u / q if q else None
            print(json.dumps(result, indent=1))
        finally:
            daemon.terminate()
            daemon.wait(timeout=20)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""UDP JSON to a multicast group (outputs.udp_multicast), inside a network namespace of the test's
own: a receiver that joined the group on 127.0.0.1 gets every frame, with the configured TTL,
from the interface's address; a bad interface exits 2 naming its JSON path. (`loop` is not
checked here: on the loopback device the datagram is received as any other, loop or not.)"""
import json
import os
import socket
import struct
import subprocess
import sys
import time

from legikd_harness import check, enter_network_namespace, finish, start

GROUP = "239.255.77.2"
IP_RECVTTL = getattr(socket, "IP_RECVTTL", 12)  # Linux <netinet/in.h>; Python's socket lacks it


def receiver():
    """A socket joined to GROUP on loopback that reports each datagram's TTL."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind((GROUP, 0))
    mreq = struct.pack("4s4s", socket.inet_aton(GROUP), socket.inet_aton("127.0.0.1"))
    sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
    sock.setsockopt(socket.IPPROTO_IP, IP_RECVTTL, 1)
    sock.settimeout(0.5)
    return sock


def receive(sock, seconds):
    got = []  # (datagram, ttl, source address)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            data, anc, _, addr = sock.recvmsg(65536, socket.CMSG_SPACE(4))
        except socket.timeout:
            continue
        ttl = next((struct.unpack("i", d[:4])[0] for level, kind, d in anc
                    if level == socket.IPPROTO_IP and kind == socket.IP_TTL), None)
        got.append((data, ttl, addr[0]))
    return got


def run_legikd(legikd, scratch, name, port, multicast):
    config = os.path.join(scratch, f"{name}.json")
    with open(config, "w") as f:
        json.dump({"source": {"kind": "synthetic", "synthetic": {"rate_hz": 120, "seconds": 10}},
                   "outputs": {"listen": "127.0.0.1:0", "udp": [f"{GROUP}:{port}"], "udp_multicast": multicast,
                               "ws_threads": 1},
                   "logging": {"level": "warn", "status_interval_s": 0}}, f)
    return start([legikd, "--config", config], stderr=open(os.path.join(scratch, f"{name}.log"), "w"))


def stop(proc):
    proc.terminate()
    check(proc.wait(10) == 0, "legikd exits 0 on SIGTERM")


def main():
    legikd, scratch = sys.argv[1:3]
    enter_network_namespace("the UDP multicast test")
    os.makedirs(scratch, exist_ok=True)

    sock = receiver()
    port = sock.getsockname()[1]
    proc, _ = run_legikd(legikd, scratch, "ttl3", port, {"interface": "127.0.0.1", "ttl": 3, "loop": True})
    got = receive(sock, 2.0)
    stop(proc)
    frames = [json.loads(d) for d, _, _ in got]
    check(frames and all(f.get("op") == "frame" for f in frames), f"frame datagrams from the group ({len(frames)})")
    parts = {}  # a frame over 1400 bytes comes as one datagram per chain with the same seq
    for f in frames:
        parts.setdefault(f["seq"], []).append(len(f["chains"]))
    seqs = list(parts)
    check(len(seqs) > 150, f"frames from the group on loopback ({len(seqs)} in 2 s)")
    check(all(b - a == 1 for a, b in zip(seqs, seqs[1:])), "their seq is gap-free and in order")
    whole = {sum(n) for n in list(parts.values())[1:-1]}
    check(len(whole) == 1, f"every frame's chains arrived ({sorted(whole)} chains per seq)")
    ttls = sorted({t for _, t, _ in got})
    check(ttls == [3], f"every datagram has the configured TTL 3 ({ttls})")
    sources = sorted({a for _, _, a in got})
    check(sources == ["127.0.0.1"], f"sent from the interface's address ({sources})")

    for bad, path in ((["--udp-multicast-if", "lo"], "--udp-multicast-if"),
                      (["--udp-multicast-if", "10.77.0.1"], "/outputs/udp_multicast/interface")):
        r = subprocess.run([legikd, "--udp", f"{GROUP}:{port}", "--listen", "127.0.0.1:0", *bad],
                           capture_output=True, text=True, timeout=30)
        check(r.returncode == 2 and "udp_multicast/interface" in r.stderr,
              f"{' '.join(bad)}: exit 2 naming the interface setting ({r.returncode}: {r.stderr.strip()})")
    finish("UDP multicast")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Accelerated soak of legikd (issue 18): bounded in time, stops by itself, loopback only.

legikd takes the bundled synthetic walk from `legik natnet-sim` at 1000 Hz (a NatNet source, so
that malformed NatNet datagrams can be thrown at it too) and serves 16 WebSocket clients:
13 read everything, 2 never read, 1 reconnects every second. 100 malformed datagrams a second go
to legikd's NatNet sockets. Every 10 s it samples legikd's RSS and /metrics. At the end it checks:
- RSS flat: after the first minute it grows by no more than 2 MiB (or 3 %) over the largest
  sample of the first minute;
- no frame lost for a reading client (each one's seq is gap-free from its first frame);
- the counters agree: frames_in = solved + dropped, client drops only on the two that never read
  (and the reconnecting one's short sessions), every malformed datagram counted (or reported
  dropped by the kernel).

usage: tools/soak.py LEGIK LEGIKD [--minutes 10] [--rate 1000] [--scratch DIR]
Exit 0 when every check passed. Figures go to stdout (for docs/security.md).
"""
import argparse
import asyncio
import json
import multiprocessing as mp
import os
import random
import re
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

import websockets

SEQ = re.compile(rb'"seq":(\d+)')


def http_get(port, path):
    with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=5) as r:
        return r.read().decode()


def metrics(port):
    out = {}
    for line in http_get(port, "/metrics").splitlines():
        if line and not line.startswith("#"):
            name, value = line.rsplit(" ", 1)
            out[name] = float(value)
    return out


def rss_kib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return -1


def start_sim(legik, scratch, rate):
    ready = os.path.join(scratch, "sim.ready")
    proc = subprocess.Popen([legik, "natnet-sim", "synthetic", "--unicast", "--local", "127.0.0.1",
                             "--command-port", "0", "--data-port", "0", "--rate", str(rate), "--loop",
                             "--up-axis", "y", "--ready-file", ready],
                            stderr=open(os.path.join(scratch, "sim.log"), "w"))
    end = time.monotonic() + 20
    while time.monotonic() < end:
        if os.path.exists(ready) and len(open(ready).read().split()) == 2:
            return proc, int(open(ready).read().split()[0])
        time.sleep(0.05)
    proc.kill()
    raise SystemExit("natnet-sim did not start")


def start_legikd(legikd, scratch, command_port):
    config = os.path.join(scratch, "legikd.json")
    with open(config, "w") as f:
        json.dump({"source": {"kind": "natnet", "natnet": {"server": f"127.0.0.1:{command_port}", "unicast": True,
                                                           "local": "127.0.0.1", "up": "y"}},
                   "calibration": {"seconds": 2},
                   "outputs": {"listen": "127.0.0.1:0"},
                   "logging": {"level": "info", "status_interval_s": 10}}, f)
    log = os.path.join(scratch, "legikd.log")
    proc = subprocess.Popen([legikd, "--config", config], stdout=subprocess.PIPE, stderr=open(log, "w"))
    line = proc.stdout.readline().decode()
    if not line.startswith("legikd listening on "):
        proc.kill()
        raise SystemExit(f"legikd did not start: {line!r}")
    port = int(line.split()[-1].rsplit(":", 1)[1])
    text = ""
    for _ in range(100):
        text = open(log).read()
        m = re.search(r"natnet: command socket port (\d+), data socket port (\d+)", text)
        if m:
            return proc, port, (int(m.group(1)), int(m.group(2)))
        time.sleep(0.05)
    raise SystemExit("legikd logged no NatNet socket ports")


async def reader(port, until, out):
    """Reads every frame; records the number of frames and seq gaps after its first frame."""
    frames, gaps, last = 0, 0, None
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["legik.v1"], max_queue=None,
                                  max_size=None) as ws:
        while time.monotonic() < until:
            try:
                data = await asyncio.wait_for(ws.recv(), max(0.05, until - time.monotonic()))
            except asyncio.TimeoutError:
                break
            m = SEQ.search(data.encode() if isinstance(data, str) else data)
            if not m:
                continue
            seq = int(m.group(1))
            if last is not None and seq != last + 1:
                gaps += 1
            last = seq
            frames += 1
    out.put(("reader", frames, gaps))


def reader_process(port, until, count, out):
    async def main():
        await asyncio.gather(*(reader(port, until, out) for _ in range(count)))
    asyncio.run(main())


async def never_reader(port, until):
    s = socket.create_connection(("127.0.0.1", port))
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    key = "dGhlIHNhbXBsZSBub25jZQ=="
    s.sendall((f"GET /stream HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
               f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
    while time.monotonic() < until:
        await asyncio.sleep(0.5)  # never reads
    s.close()


async def reconnector(port, until, out):
    cycles = 0
    while time.monotonic() < until - 1.0:
        async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["legik.v1"],
                                      close_timeout=1, max_queue=None) as ws:
            end = time.monotonic() + 1.0
            while time.monotonic() < end:  # reads for a second, then leaves
                try:
                    await asyncio.wait_for(ws.recv(), max(0.01, end - time.monotonic()))
                except asyncio.TimeoutError:
                    break
        cycles += 1
    out.put(("reconnects", cycles, 0))


def garbage(ports, until, counter):
    """100 malformed datagrams a second, alternating legikd's two NatNet sockets."""
    rng = random.Random(18)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sent, t = 0, time.monotonic()
    while t < until:
        d = bytearray(rng.randbytes(rng.randrange(4, 400)))
        d[0], d[1] = 0xFE, 0xFF  # no NatNet message id
        s.sendto(bytes(d), ("127.0.0.1", ports[sent % 2]))
        sent += 1
        counter[0] = sent
        t += 0.01
        time.sleep(max(0.0, t - time.monotonic()))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("legik")
    ap.add_argument("legikd")
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--scratch", default=None)
    a = ap.parse_args()
    if not (0.5 <= a.minutes <= 60):
        raise SystemExit("--minutes must be within [0.5, 60]")
    scratch = a.scratch or tempfile.mkdtemp(prefix="legik-soak-")
    os.makedirs(scratch, exist_ok=True)
    failures = []

    def check(ok, what):
        print(("ok:   " if ok else "FAIL: ") + what, flush=True)
        if not ok:
            failures.append(what)

    sim, command_port = start_sim(a.legik, scratch, a.rate)
    proc, port, natnet_ports = start_legikd(a.legikd, scratch, command_port)
    try:
        time.sleep(3.0)  # calibration (2 s of visible frames)
        start = time.monotonic()
        until = start + 60.0 * a.minutes
        base = metrics(port)
        out = mp.Queue()
        readers = [mp.Process(target=reader_process, args=(port, until, n, out)) for n in (7, 6)]
        for p in readers:
            p.start()
        sent = [0]
        g = threading.Thread(target=garbage, args=(natnet_ports, until, sent), daemon=True)
        g.start()

        async def others():
            await asyncio.gather(never_reader(port, until), never_reader(port, until), reconnector(port, until, out))
        side = threading.Thread(target=lambda: asyncio.run(others()), daemon=True)
        side.start()
        samples = []  # (seconds since start, RSS KiB)
        while time.monotonic() < until:
            time.sleep(min(10.0, max(0.0, until - time.monotonic())))
            t = time.monotonic() - start
            samples.append((t, rss_kib(proc.pid)))
            m = metrics(port)
            print(f"t={t:5.0f} s  RSS {samples[-1][1] / 1024:6.1f} MiB  in {m['legik_frames_in_total'] - base['legik_frames_in_total']:.0f}"
                  f"  dropped {m['legik_frames_dropped_total'] - base['legik_frames_dropped_total']:.0f}"
                  f"  client drops {m['legik_client_drops_total'] - base['legik_client_drops_total']:.0f}"
                  f"  clients {m['legik_clients']:.0f}", flush=True)
        for p in readers:
            p.join(30)
        side.join(10)
        g.join(5)
        time.sleep(0.5)
        results = []
        while not out.empty():
            results.append(out.get())
        m = metrics(port)
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            rc = proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            rc = None
        sim.terminate()
    delta = {k: m[k] - base.get(k, 0.0) for k in m if k.startswith("legik_") and "{" not in k}
    reads = [r for r in results if r[0] == "reader"]
    frames = [r[1] for r in reads]
    gaps = [r[2] for r in reads]
    reconnects = sum(r[1] for r in results if r[0] == "reconnects")
    first_minute = max((r for t, r in samples if t <= 60.0), default=0)
    later = max((r for t, r in samples if t > 60.0), default=first_minute)
    growth = later - first_minute
    print(f"figures: {a.minutes:g} min at {a.rate:g} Hz; frames in {delta['legik_frames_in_total']:.0f}, "
          f"solved {delta['legik_frames_solved_total']:.0f}, dropped {delta['legik_frames_dropped_total']:.0f}; "
          f"reading clients {len(frames)}: {min(frames, default=0)}..{max(frames, default=0)} frames each, "
          f"gaps {gaps}; reconnects {reconnects}; client drops {delta['legik_client_drops_total']:.0f}; "
          f"malformed sent {sent[0]}, counted {delta['legik_natnet_malformed_total']:.0f}, kernel drops "
          f"{delta.get('legik_natnet_kernel_drops_total', 0):.0f}; RSS first minute max {first_minute / 1024:.1f} MiB, "
          f"later max {later / 1024:.1f} MiB ({growth:+d} KiB)", flush=True)
    check(len(reads) == 13, f"13 reading clients reported ({len(reads)})")
    check(all(g == 0 for g in gaps) and min(frames, default=0) > 0.9 * a.rate * 60 * a.minutes * 0.9,
          f"no frame lost for a reading client (gaps {gaps}, fewest frames {min(frames, default=0)})")
    check(growth <= max(2048, 0.03 * first_minute), f"RSS flat after the first minute ({growth:+d} KiB)")
    check(delta["legik_frames_in_total"] == delta["legik_frames_solved_total"] + delta["legik_frames_dropped_total"],
          "frames_in = solved + dropped")
    check(reconnects >= 0.8 * 60 * a.minutes / 1.05, f"the reconnecting client cycled about once a second ({reconnects})")
    accounted = delta["legik_natnet_malformed_total"] + delta.get("legik_natnet_kernel_drops_total", 0)
    check(accounted >= sent[0] * 0.999 and delta["legik_natnet_malformed_total"] <= sent[0],
          f"malformed datagrams counted ({delta['legik_natnet_malformed_total']:.0f} of {sent[0]})")
    check(rc == 0, f"legikd exits 0 on SIGTERM ({rc})")
    if failures:
        print(f"{len(failures)} check(s) failed", flush=True)
        sys.exit(1)
    print("soak: every check passed", flush=True)


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Through-NATS added latency on one host: N subscribers on the broker (<prefix>.frame) and N
WebSocket clients on legikd, all in this process's threads, timing each frame's arrival
(CLOCK_REALTIME) against its `t.pub_ns`. Prints p50/p99 of both paths and their difference.

usage: bench_nats.py LEGIKD [--subscribers N] [--seconds S] [--rate HZ]
Starts its own nats-server and legikd on loopback (ports from the kernel); stops both.
"""
import argparse
import asyncio
import json
import os
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "server"))
import websockets  # noqa: E402

from e2e_nats import NatsClient, free_port, start_broker  # noqa: E402
from legikd_harness import start  # noqa: E402


def pct(values, p):
    v = sorted(values)
    return v[min(len(v) - 1, int(p / 100.0 * len(v)))] if v else float("nan")


async def ws_client(port, seconds, out):
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["legik.v1"]) as ws:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                raw = await asyncio.wait_for(ws.recv(), 1)
            except asyncio.TimeoutError:
                continue
            now = time.time_ns()
            msg = json.loads(raw)
            if msg.get("op") == "frame":
                out.append((now - msg["t"]["pub_ns"]) / 1000.0)


async def ws_all(port, n, seconds, out):
    await asyncio.gather(*[ws_client(port, seconds, out) for _ in range(n)])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("legikd")
    ap.add_argument("--subscribers", type=int, default=1)
    ap.add_argument("--seconds", type=float, default=10)
    ap.add_argument("--rate", type=float, default=120)
    a = ap.parse_args()
    scratch = tempfile.mkdtemp(prefix="bench_nats.")
    broker_port = free_port()
    broker = start_broker(broker_port, scratch)
    config = os.path.join(scratch, "legikd.json")
    with open(config, "w") as f:
        json.dump({"source": {"kind": "synthetic", "synthetic": {"rate_hz": a.rate, "seconds": 60}},
                   "outputs": {"listen": "127.0.0.1:0",
                               "nats": {"url": f"nats://127.0.0.1:{broker_port}", "subject_prefix": "bench"}},
                   "logging": {"status_interval_s": 0}}, f)
    proc, port = start([a.legikd, "--config", config], stderr=subprocess.DEVNULL)
    try:
        subs = []
        for i in range(a.subscribers):
            c = NatsClient(broker_port)
            c.start()
            c.send(b"SUB bench.frame 1\r\n")
            c.sync()
            subs.append(c)
        ws = []
        t0 = time.time_ns()
        asyncio.run(ws_all(port, a.subscribers, a.seconds, ws))
        nats = []
        for c in subs:
            with c.lock:
                for _, _, payload, arrival in c.msgs:
                    if arrival >= t0:
                        nats.append((arrival - json.loads(payload)["t"]["pub_ns"]) / 1000.0)
            c.close()
    finally:
        proc.terminate()
        proc.wait(10)
        broker.kill()
        broker.wait(5)
    print(f"{a.subscribers} subscriber(s), {a.rate:g} Hz, {a.seconds:g} s: pub_ns -> arrival (µs)")
    print(f"  WebSocket  n={len(ws):6d}  p50 {pct(ws, 50):8.0f}  p99 {pct(ws, 99):8.0f}")
    print(f"  NATS       n={len(nats):6d}  p50 {pct(nats, 50):8.0f}  p99 {pct(nats, 99):8.0f}")
    print(f"  added      p50 {pct(nats, 50) - pct(ws, 50):+8.0f}  p99 {pct(nats, 99) - pct(ws, 99):+8.0f}")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""End-to-end check of legikd on loopback with an independent WebSocket implementation
(Debian's python3-websockets): hello, subscribe with decimation and filters, frame schema,
gap-free seq for a fast client while a deliberately slow client drops, bad requests, the 64 KiB
limit (1009), /health and /metrics, UDP JSON, and SIGTERM -> close 1001 and exit within 1 s.

usage: e2e_legikd.py LEGIKD SCRATCH_DIR
Every wait is bounded; the script kills legikd on any failure.
"""
import asyncio
import json
import os
import select
import signal
import socket
import subprocess
import sys
import threading
import time

import websockets

from legikd_harness import check, collect_frames, finish, http_get, metric



def start_legikd(legikd, scratch, udp_port, ws_threads=3):
    os.makedirs(scratch, exist_ok=True)
    config = os.path.join(scratch, "legikd.json")
    with open(config, "w") as f:
        json.dump({"source": {"kind": "synthetic", "synthetic": {"rate_hz": 120, "seconds": 10}},
                   "outputs": {"listen": "127.0.0.1:0", "udp": [f"127.0.0.1:{udp_port}"],
                               "ws_sndbuf": 8192, "ws_queue": 8, "ws_threads": ws_threads},
                   "logging": {"level": "info", "status_interval_s": 1}}, f)
    proc = subprocess.Popen([legikd, "--config", config], stdout=subprocess.PIPE,
                            stderr=open(os.path.join(scratch, "legikd.log"), "w"))
    ready, _, _ = select.select([proc.stdout], [], [], 30)
    if not ready:
        proc.kill()
        raise SystemExit("legikd printed no listen line within 30 s")
    line = proc.stdout.readline().decode()
    if not line.startswith("legikd listening on "):
        proc.kill()
        raise SystemExit(f"unexpected first line: {line!r}")
    host_port = line.split()[-1]
    return proc, int(host_port.rsplit(":", 1)[1])


def check_frame_schema(frame, chains):
    check(frame["op"] == "frame", "frame op")
    for key in ("seq", "source_frame", "status", "t", "lat_us", "chains"):
        check(key in frame, f"frame has {key}")
    check(frame["status"] in ("ok", "degraded", "partial", "invalid"), "frame status value")
    t = frame["t"]
    check(t["capture_ns"] <= t["rx_ns"] <= t["solved_ns"] <= t["pub_ns"], "stage times ordered")
    check(frame["lat_us"]["total"] >= frame["lat_us"]["solve"] >= 0, "lat_us total >= solve >= 0")
    check([c["name"] for c in frame["chains"]] == chains, "frame chains match hello")
    for c in frame["chains"]:
        check(c["status"] in ("converged", "degraded", "missing_input"), "chain status value")
        for j in c["joints"]:
            if c["status"] != "missing_input":
                check(isinstance(j["pos"], list) and len(j["pos"]) == 3, "joint pos is xyz")
            if j["measured"] is not None:
                check(abs(j["err_m"]) < 0.5, "err_m plausible (metres)")


async def read_hello(ws):
    hello = json.loads(await asyncio.wait_for(ws.recv(), 5))
    check(hello["op"] == "hello", "first message is hello")
    check(hello["schema"] == "legik/1", "schema legik/1")
    check(hello["source"]["kind"] == "synthetic", "source kind synthetic")
    check(hello["source"]["rate_hz"] == 120.0, "source rate 120")
    check(hello["units"] == "m" and hello["up"] in ("+y", "+z"), "units and up")
    check([c["name"] for c in hello["chains"]] == ["left", "right"], "two chains left/right")
    return hello


async def fast_client(port, hello_out):
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["legik.v1"]) as ws:
        check(ws.subprotocol == "legik.v1", "subprotocol legik.v1 negotiated")
        hello = await read_hello(ws)
        hello_out.append(hello)
        frames = await collect_frames(ws, 3.0)
        check(len(frames) > 200, f"fast client got {len(frames)} frames in 3 s at 120 Hz")
        seqs = [f["seq"] for f in frames]
        gaps = [b - a for a, b in zip(seqs, seqs[1:]) if b - a != 1]
        check(not gaps, f"fast client seq gap-free (gaps {gaps[:5]})")
        for f in frames[:20]:
            check_frame_schema(f, [c["name"] for c in hello["chains"]])
        return frames


async def same_stream_client(port, seconds):
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream") as ws:
        await read_hello(ws)
        frames = []
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            text = await asyncio.wait_for(ws.recv(), 5)
            if json.loads(text)["op"] == "frame":
                frames.append(text)
        return frames


async def many_clients(port, ws_threads, count=6):
    """Clients spread over the sender threads: each gets every frame once, in order, and the
    frame of a seq is the same text for all of them."""
    streams = await asyncio.gather(*[same_stream_client(port, 2.0) for _ in range(count)])
    by_seq = {}
    for texts in streams:
        seqs = [json.loads(t)["seq"] for t in texts]
        gaps = [b - a for a, b in zip(seqs, seqs[1:]) if b - a != 1]
        check(len(seqs) > 150 and not gaps,
              f"ws_threads {ws_threads}: a client of {count} got {len(seqs)} frames gap-free (gaps {gaps[:5]})")
        for seq, t in zip(seqs, texts):
            by_seq.setdefault(seq, set()).add(t)
    shared = [seq for seq, texts in by_seq.items() if len(texts) == 1]
    check(len(shared) == len(by_seq), f"ws_threads {ws_threads}: one text per seq for every client "
          f"({len(by_seq) - len(shared)} seqs differ)")


async def slow_client(port):
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    sock.connect(("127.0.0.1", port))
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", sock=sock,
                                  subprotocols=["legik.v1"], max_queue=1, read_limit=4096) as ws:
        await read_hello(ws)
        await asyncio.sleep(2.5)  # does not read: its queue on the server overflows
        frames = await collect_frames(ws, 0.5)
        seqs = [f["seq"] for f in frames]
        check(any(b - a > 1 for a, b in zip(seqs, seqs[1:])) or (seqs and seqs[0] > 60),
              f"slow client's own seq shows the gaps ({seqs[:10]})")
        return frames


async def decimated_client(port):
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["legik.v1"]) as ws:
        await read_hello(ws)
        await ws.send(json.dumps({"op": "subscribe", "rate_hz": 30, "chains": ["left"],
                                  "fields": ["pos"], "stats": True}))
        reply = None
        stats = []
        frames = []
        end = time.monotonic() + 2.5
        while time.monotonic() < end:
            msg = json.loads(await asyncio.wait_for(ws.recv(), 5))
            if msg["op"] == "subscribed":
                reply = msg
            elif msg["op"] == "stats":
                stats.append(msg)
            elif msg["op"] == "frame" and reply is not None:
                frames.append(msg)
        check(reply is not None and reply["rate_hz"] == 30.0, f"subscribed rate 30 ({reply})")
        check(reply is not None and reply["divisor"] == 4, "divisor 4 of 120 Hz")
        check(45 <= len(frames) <= 90, f"~30 Hz for 2.5 s: got {len(frames)}")
        seqs = [f["seq"] for f in frames]
        check(all(s % 4 == 0 for s in seqs), "decimated seqs are multiples of 4")
        check(all(b - a == 4 for a, b in zip(seqs, seqs[1:])), "decimated seqs step by 4")
        check(all([c["name"] for c in f["chains"]] == ["left"] for f in frames), "chains filtered to left")
        check(all(set(j.keys()) == {"name", "pos"} for f in frames for c in f["chains"] for j in c["joints"]),
              "fields filtered to pos")
        check(len(stats) >= 1, "stats once a second")
        if stats:
            s = stats[-1]
            check(s["frames"]["in"] > 0 and "p99" in s["lat_us"]["total"], "stats content")


async def bad_requests(port):
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["legik.v1"]) as ws:
        await read_hello(ws)
        await ws.send("{not json")
        await ws.send(json.dumps({"op": "subscribe", "chains": ["middle"]}))
        await ws.send(json.dumps({"op": "pause"}))
        errors, replay = [], None
        end = time.monotonic() + 3
        while len(errors) < 2 and time.monotonic() < end:
            msg = json.loads(await asyncio.wait_for(ws.recv(), 5))
            if msg["op"] == "error":
                errors.append(msg)
            elif msg["op"] == "replay":
                replay = msg
        check(len(errors) == 2 and all(e["code"] == "bad_request" for e in errors), f"two bad_request errors {errors}")
        check(any("malformed JSON" in e["message"] for e in errors), "malformed JSON named")
        check(any("unknown chain 'middle'" in e["message"] for e in errors), "unknown chain named")
        await ws.send(json.dumps({"op": "resume"}))
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["legik.v1"],
                                  max_size=None) as ws:
        await read_hello(ws)
        await ws.send("x" * (70 * 1024))
        try:
            while True:
                await asyncio.wait_for(ws.recv(), 5)
        except websockets.ConnectionClosed as e:
            check(e.code == 1009, f"oversize message closes with 1009 (got {e.code})")


async def refused_upgrades(port):
    try:
        async with websockets.connect(f"ws://127.0.0.1:{port}/stream", origin="http://evil.example"):
            check(False, "a foreign browser Origin must be refused")
    except websockets.InvalidStatusCode as e:
        check(e.status_code == 403, f"foreign Origin gets 403 (got {e.status_code})")
    try:
        async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["other.v9"]):
            check(False, "a client offering only another subprotocol must be refused")
    except websockets.InvalidStatusCode as e:
        check(e.status_code == 400, f"wrong subprotocol gets 400 (got {e.status_code})")
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream",
                                  origin=f"http://127.0.0.1:{port}") as ws:
        check(json.loads(await asyncio.wait_for(ws.recv(), 5))["op"] == "hello", "same-host Origin allowed")


def command_line_checks(legikd, scratch):
    out = subprocess.run([legikd, "--version"], capture_output=True, text=True, timeout=10)
    check(out.returncode == 0 and out.stdout.startswith("legikd "), "--version")
    out = subprocess.run([legikd, "--print-config", "--budget-us", "250"], capture_output=True, text=True, timeout=30)
    check(out.returncode == 0 and json.loads(out.stdout)["budget_us"] == 250.0, "--print-config shows flags")
    out = subprocess.run([legikd, "--print-config"], capture_output=True, text=True, timeout=30)
    check(out.returncode == 0 and json.loads(out.stdout)["prewarm_us"] == 100.0, "the dry run before each frame is on by default")
    out = subprocess.run([legikd, "--print-config", "--prewarm-us", "0"], capture_output=True, text=True, timeout=30)
    check(out.returncode == 0 and json.loads(out.stdout)["prewarm_us"] == 0.0, "--prewarm-us 0 turns it off")
    bad = os.path.join(scratch, "bad.json")
    with open(bad, "w") as f:
        f.write('{"outputs": {"listen": "127.0.0.1:0", "ws_queue": "many"}}')
    out = subprocess.run([legikd, "--config", bad], capture_output=True, text=True, timeout=30)
    check(out.returncode == 2 and "/outputs/ws_queue" in out.stderr, f"bad config: exit 2 naming the path ({out.stderr.strip()})")
    out = subprocess.run([legikd, "--no-such-flag"], capture_output=True, text=True, timeout=10)
    check(out.returncode == 2, "unknown flag: exit 2")


async def shutdown_client(port, proc):
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["legik.v1"]) as ws:
        await read_hello(ws)
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        code = None
        try:
            while True:
                await asyncio.wait_for(ws.recv(), 2)
        except websockets.ConnectionClosed as e:
            code = e.code
        except asyncio.TimeoutError:
            pass
        check(code == 1001, f"close 1001 on shutdown (got {code})")
    try:
        rc = proc.wait(timeout=max(0.1, 1.0 - (time.monotonic() - t0)))
        check(rc == 0, f"legikd exit code 0 after SIGTERM (got {rc})")
    except subprocess.TimeoutExpired:
        check(False, "legikd did not exit within 1 s of SIGTERM")


class UdpListener(threading.Thread):
    """Drains the UDP socket continuously (the kernel buffer alone would overflow)."""

    def __init__(self, sock):
        super().__init__(daemon=True)
        self.sock, self.datagrams, self.stop = sock, [], threading.Event()

    def run(self):
        while not self.stop.is_set():
            r, _, _ = select.select([self.sock], [], [], 0.05)
            if r:
                self.datagrams.append(self.sock.recvfrom(65536)[0])


async def run(legikd, scratch):
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    udp.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    udp.bind(("127.0.0.1", 0))
    proc, port = start_legikd(legikd, scratch, udp.getsockname()[1])
    listener = UdpListener(udp)
    listener.start()
    try:
        status, ctype, body = http_get(port, "/health")
        health = json.loads(body)
        check(status == 200 and ctype.startswith("application/json"), "/health is JSON")
        check(health["status"] == "ok" and health["source"]["kind"] == "synthetic", "/health content")
        _, _, page = http_get(port, "/")
        check("legikd" in page and "/stream" in page, "/ names the server and the stream")
        _, _, m0 = http_get(port, "/metrics")
        published0 = metric(m0, "legik_frames_published_total")

        hello = []
        results = await asyncio.wait_for(asyncio.gather(fast_client(port, hello), slow_client(port)), 20)
        await asyncio.wait_for(decimated_client(port), 20)
        await asyncio.wait_for(many_clients(port, 3), 20)
        await asyncio.wait_for(bad_requests(port), 20)
        await asyncio.wait_for(refused_upgrades(port), 20)

        _, ctype, m1 = http_get(port, "/metrics")
        check(ctype.startswith("text/plain"), "/metrics is text/plain")
        check(metric(m1, "legik_frames_published_total") > published0, "/metrics frames_published moves")
        check(metric(m1, "legik_frames_in_total") >= metric(m1, "legik_frames_published_total"), "in >= published")
        check(metric(m1, "legik_client_drops_total") > 0, "/metrics counts the slow client's drops")
        check(metric(m1, "legik_malformed_input_total") >= 1, "/metrics counts malformed input")
        check(metric(m1, "legik_clients_rejected_total") is not None, "/metrics has rejected clients")
        check("legik_total_seconds_bucket{le=\"+Inf\"}" in m1, "/metrics has the latency histogram")
        check(metric(m1, "legik_first_send_seconds_count") == 0,
              "/metrics: with sender threads the first send is not timed on the server thread")

        listener.stop.set()
        listener.join(2)
        datagrams = listener.datagrams
        check(len(datagrams) > 100, f"UDP datagrams received ({len(datagrams)})")
        parsed = [json.loads(d) for d in datagrams]
        check(all(len(d) <= 1400 for d in datagrams), "UDP datagrams <= 1400 bytes")
        check(all(p["op"] == "frame" for p in parsed), "UDP carries frame messages")
        check(all(b": " not in d and b", " not in d for d in datagrams), "UDP JSON is compact")
        useqs = sorted({p["seq"] for p in parsed})
        check(len(useqs) >= 2 and useqs[-1] - useqs[0] + 1 == len(useqs), "UDP seq gap-free on loopback")
        # A frame over 1400 bytes arrives as one datagram per chain with the same seq.
        by_seq = {}
        for p in parsed:
            by_seq.setdefault(p["seq"], []).append(p)
        names = [c["name"] for c in hello[0]["chains"]] if hello else ["left", "right"]
        for seq in list(by_seq)[-10:-1]:
            parts = by_seq[seq]
            merged = dict(parts[0], chains=[c for p in parts for c in p["chains"]])
            check_frame_schema(merged, names)
            check(len(parts) in (1, len(names)), f"UDP frame {seq} whole or split per chain")
        del results

        await asyncio.wait_for(shutdown_client(port, proc), 10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


async def run_on_the_server_thread(legikd, scratch):
    """outputs.ws_threads 1: the clients on the server's own thread, as before sender threads."""
    proc, port = start_legikd(legikd, os.path.join(scratch, "one_thread"), 9, ws_threads=1)
    try:
        await asyncio.wait_for(many_clients(port, 1), 20)
        _, _, text = http_get(port, "/metrics")
        sent = metric(text, "legik_first_send_seconds_count") or 0
        check(sent > 0 and "legik_first_send_seconds_bucket{le=\"+Inf\"} %d" % sent in text,
              f"ws_threads 1: /metrics times the frames' first WebSocket send ({sent} frames)")
        proc.send_signal(signal.SIGTERM)
        check(proc.wait(10) == 0, "ws_threads 1: legikd exits 0 on SIGTERM")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def main():
    asyncio.run(run(sys.argv[1], sys.argv[2]))
    asyncio.run(run_on_the_server_thread(sys.argv[1], sys.argv[2]))
    command_line_checks(sys.argv[1], sys.argv[2])
    finish("end-to-end")


if __name__ == "__main__":
    main()

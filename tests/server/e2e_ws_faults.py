#!/usr/bin/python3
"""WebSocket fault tests of a real legikd on loopback (client: Debian's python3-websockets):
the 64 KiB message limit (exactly 64 KiB is answered, one byte more closes with 1009), malformed
JSON (an error naming line and column, the connection stays usable), a request flood from a
client that does not read (every reply arrives once it reads), 200 connect/disconnect cycles of
four kinds (sessions back to 0, RSS before/after), a client that never reads (its frames are
dropped for it alone, another client's seq stays gap-free, RSS stays flat), the same at speed max
(it holds the replay back only until it has stalled for 2 s) and the client limit
(HTTP 503, a freed slot is reused); then, on a second legikd, the HTTP front door: a Host header
that is no IP address, localhost or configured name gets 421 (DNS rebinding), connections past
the per-address limit are closed at accept, and a client that sends its request one byte at a
time (slowloris) is cut off after the 10 s request timeout. Prints the figures (RSS, drops,
cycle counts).

usage: e2e_ws_faults.py LEGIKD SCRATCH_DIR [--sanitized]
--sanitized: legikd is an ASan build; its allocator quarantine is capped so RSS stays meaningful.
Every wait is bounded; legikd is killed on any failure.
"""
import asyncio
import json
import os
import socket
import subprocess
import sys
import time
import urllib.request

import websockets

from legikd_harness import check, finish, raw_ws_upgrade, rss_kib, start

SANITIZED = "--sanitized" in sys.argv
MAX_CLIENTS = 8
URI = "ws://127.0.0.1:{}/stream"




def start_legikd(legikd, scratch):
    os.makedirs(scratch, exist_ok=True)
    config = os.path.join(scratch, "legikd.json")
    with open(config, "w") as f:
        json.dump({"source": {"kind": "synthetic", "synthetic": {"rate_hz": 120, "seconds": 10}},
                   "outputs": {"listen": "127.0.0.1:0", "ws_sndbuf": 8192, "ws_queue": 8,
                               "max_clients": MAX_CLIENTS},
                   "logging": {"level": "warn", "status_interval_s": 0}}, f)
    env = dict(os.environ)
    if SANITIZED:
        env["ASAN_OPTIONS"] = env.get("ASAN_OPTIONS", "") + ":quarantine_size_mb=16"
    return start([legikd, "--config", config], stderr=open(os.path.join(scratch, "legikd.log"), "w"), env=env)


def get(port, path):
    with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=5) as r:
        return r.read().decode()


def health(port):
    return json.loads(get(port, "/health"))


def client_dropped(port):
    """{client id: frames dropped} from /metrics."""
    out = {}
    for line in get(port, "/metrics").splitlines():
        if line.startswith('legik_client_dropped_total{client="'):
            out[int(line.split('"')[1])] = int(line.split()[1])
    return out


async def wait_for_clients(port, n, seconds=5.0):
    """Polls /health until `clients` and `sessions` are both n (bounded); returns the last."""
    end = time.monotonic() + seconds
    h = health(port)
    while (h["clients"] != n or h.get("sessions") != n) and time.monotonic() < end:
        await asyncio.sleep(0.05)
        h = health(port)
    return h


async def recv_json(ws, seconds=5.0):
    return json.loads(await asyncio.wait_for(ws.recv(), seconds))


async def next_of(ws, op, seconds=5.0):
    """The next message with this op (frames in between are skipped)."""
    end = time.monotonic() + seconds
    while True:
        msg = await recv_json(ws, max(0.01, end - time.monotonic()))
        if msg["op"] == op:
            return msg


async def oversize(port):
    malformed0 = health_metric(port, "legik_malformed_input_total")
    async with websockets.connect(URI.format(port), max_size=None) as ws:
        await next_of(ws, "hello")
        prefix, suffix = '{"op":"subscribe","pad":"', '"}'
        at_limit = prefix + "x" * (64 * 1024 - len(prefix) - len(suffix)) + suffix
        await ws.send(at_limit)
        reply = await next_of(ws, "error")
        check(len(at_limit) == 65536 and "unknown key 'pad'" in reply["message"],
              f"a 65536-byte message is read and answered ({reply['message'][:60]})")
        await ws.send(at_limit[:-2] + 'x"}')
        code = None
        try:
            while True:
                await asyncio.wait_for(ws.recv(), 5)
        except websockets.ConnectionClosed as e:
            code = e.code
        check(code == 1009, f"a 65537-byte message closes with 1009 (got {code})")
    async with websockets.connect(URI.format(port)) as ws:
        check((await next_of(ws, "hello"))["op"] == "hello", "legikd serves new clients after a 1009")
    check(health_metric(port, "legik_malformed_input_total") >= malformed0 + 1,
          "the oversize message is counted as malformed input")


def health_metric(port, name):
    for line in get(port, "/metrics").splitlines():
        if line.startswith(name + " "):
            return float(line.split()[1])
    return -1.0


async def malformed(port):
    async with websockets.connect(URI.format(port), subprotocols=["legik.v1"]) as ws:
        await next_of(ws, "hello")
        await ws.send('{"op":"subscribe","chains":[left]}')
        e = await next_of(ws, "error")
        check(e["code"] == "bad_request" and e["message"].startswith("malformed JSON: parse error at line 1, column 29"),
              f"malformed JSON is answered with where it broke ({e['message']})")
        await ws.send("[1, 2]")
        e = await next_of(ws, "error")
        check('string "op"' in e["message"], f"a JSON array is refused naming op ({e['message']})")
        await ws.send('{"op":"subscribe","chains":["right"],"fields":["pos"]}')
        s = await next_of(ws, "subscribed")
        check(s["chains"] == ["right"], "the same connection subscribes after the errors")
        f = await next_of(ws, "frame")
        check([c["name"] for c in f["chains"]] == ["right"], "and gets the frames it asked for")


async def flood(port, requests=300):
    """Requests sent while not reading: the server stops reading instead of dropping replies."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    sock.connect(("127.0.0.1", port))
    async with websockets.connect(URI.format(port), sock=sock, max_queue=1, read_limit=4096) as ws:
        await next_of(ws, "hello")
        await asyncio.sleep(0.5)  # frames fill both socket buffers: the server's writes stall
        for i in range(requests):
            await ws.send(json.dumps({"op": "subscribe", "rate_hz": 120 - (i % 100)}))
        await asyncio.sleep(1.0)
        replies, frames = 0, 0
        end = time.monotonic() + 20
        while replies < requests and time.monotonic() < end:
            msg = await recv_json(ws)
            replies += msg["op"] == "subscribed"
            frames += msg["op"] == "frame"
        check(replies == requests, f"all {requests} replies of a request flood arrive ({replies}; {frames} frames between)")
        check((await next_of(ws, "frame"))["op"] == "frame", "the flooding client still gets frames")


async def one_cycle(port, kind):
    if kind == 0:  # clean: hello, close handshake
        async with websockets.connect(URI.format(port)) as ws:
            await next_of(ws, "hello")
    elif kind == 1:  # closes without reading anything
        ws = await websockets.connect(URI.format(port))
        await ws.close()
    elif kind == 2:  # TCP reset right after the handshake, no close frame
        sock, _ = raw_ws_upgrade(port)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
        sock.close()
    else:  # a request in flight, then gone
        async with websockets.connect(URI.format(port)) as ws:
            await ws.send('{"op":"subscribe","chains":["left"],"stats":true}')


async def churn(port, proc, cycles=200):
    for i in range(20):  # warm-up: allocator pools, first-use buffers
        await one_cycle(port, i % 4)
    await wait_for_clients(port, 0)
    total0, rss0 = health_metric(port, "legik_clients_total"), rss_kib(proc)
    t0 = time.monotonic()
    for i in range(cycles):
        await one_cycle(port, i % 4)
    seconds = time.monotonic() - t0
    h = await wait_for_clients(port, 0)
    rss1 = rss_kib(proc)
    accepted = health_metric(port, "legik_clients_total") - total0
    print(f"figures: {cycles} connect/disconnect cycles in {seconds:.1f} s; {accepted:.0f} accepted; "
          f"RSS {rss0} KiB before, {rss1} KiB after ({rss1 - rss0:+d} KiB)", flush=True)
    check(accepted == cycles, f"every cycle was a session ({accepted:.0f} of {cycles})")
    check(h["clients"] == 0 and h.get("sessions") == 0,
          f"clients and live sessions back to 0 ({h['clients']}, {h.get('sessions')})")
    bound = 32768 if SANITIZED else 8192
    check(rss1 - rss0 < bound, f"RSS grew by less than {bound} KiB over {cycles} cycles")
    async with websockets.connect(URI.format(port)) as ws:
        await next_of(ws, "hello")
        check((await next_of(ws, "frame"))["op"] == "frame", "legikd still serves frames after the cycles")


async def never_reader(port, proc):
    stalled, _ = raw_ws_upgrade(port, rcvbuf=4096)  # reads the 101, then nothing ever again
    async with websockets.connect(URI.format(port)) as ws:
        await next_of(ws, "hello")
        await ws.send('{"op":"subscribe","stats":true}')
        await next_of(ws, "subscribed")
        seqs, me = [], None
        rss_early, end = None, time.monotonic() + 5.0
        t_early = time.monotonic() + 1.0
        while time.monotonic() < end:
            msg = await recv_json(ws)
            if msg["op"] == "frame":
                seqs.append(msg["seq"])
            elif msg["op"] == "stats":
                me = msg["client"]["id"]
            if rss_early is None and time.monotonic() >= t_early:
                rss_early = rss_kib(proc)
        rss_late = rss_kib(proc)
        gaps = [b - a for a, b in zip(seqs, seqs[1:]) if b - a != 1]
        check(len(seqs) > 400 and not gaps, f"the reading client's seq is gap-free ({len(seqs)} frames, gaps {gaps[:5]})")
        dropped = client_dropped(port)
        others = {k: v for k, v in dropped.items() if k != me}
        print(f"figures: never-reading client dropped {sorted(others.values())} frames; reading client "
              f"{dropped.get(me)}; RSS {rss_early} KiB at 1 s, {rss_late} KiB at 5 s "
              f"({rss_late - rss_early:+d} KiB)", flush=True)
        check(me is not None and dropped.get(me) == 0, "the reading client lost no frame")
        check(any(v > 300 for v in others.values()), "the never-reading client's frames are dropped")
        bound = 8192 if SANITIZED else 2048
        check(rss_late - rss_early < bound, f"RSS flat while a client never reads (< {bound} KiB)")
    stalled.close()
    h = await wait_for_clients(port, 0)
    check(h["clients"] == 0, "the never-reading client is gone once its socket closes")


async def never_reader_at_max(port):
    """Speed max waits for clients that read; one that stops reading holds it back only until its
    write in flight is 2 s old (kReplayStallTimeout), then drops frames for itself alone."""
    stalled, _ = raw_ws_upgrade(port, rcvbuf=4096)
    try:
        async with websockets.connect(URI.format(port), max_queue=None) as ws:
            await next_of(ws, "hello")
            await ws.send('{"op":"subscribe","stats":true}')
            await next_of(ws, "subscribed")
            await ws.send('{"op":"speed","speed":"max"}')
            reply = await next_of(ws, "replay")
            check(reply["speed"] == "max", f"speed max is accepted as a control ({reply['speed']})")
            seqs, sources, me = [], [], None
            t0 = time.monotonic()
            while time.monotonic() < t0 + 6.0:
                msg = await recv_json(ws)
                if msg["op"] == "frame":
                    seqs.append(msg["seq"])
                    sources.append((time.monotonic(), msg["source_frame"]))
                elif msg["op"] == "stats":
                    me = msg["client"]["id"]
            await ws.send('{"op":"speed","speed":1}')
            await next_of(ws, "replay")
            gaps = [b - a for a, b in zip(seqs, seqs[1:]) if b - a != 1]
            check(seqs and not gaps, f"at max the reading client's seq is gap-free ({len(seqs)} frames, gaps {gaps[:5]})")
            dropped = client_dropped(port)
            others = {k: v for k, v in dropped.items() if k != me}
            check(me is not None and dropped.get(me) == 0, "at max the reading client lost no frame")
            check(any(v > 0 for v in others.values()),
                  f"the never-reading client drops once it stalled ({sorted(others.values())})")
            # Past the stall timeout the replay runs at the reading client's pace, not the file's 120 Hz.
            late = [f for t, f in sources if t > t0 + 3.0]
            per_s = len(late) / 3.0
            print(f"figures: at max, the reading client took {per_s:.0f} frames/s after the stall timeout; "
                  f"never-reading client dropped {sorted(others.values())}", flush=True)
            check(per_s > 240, f"past the stall timeout the replay is not held at the file rate ({per_s:.0f} frames/s)")
    finally:
        stalled.close()
    h = await wait_for_clients(port, 0)
    check(h["clients"] == 0, "the never-reading client is gone once its socket closes")


async def control_flood(port, requests=400):
    """A client sending set_algorithm and speed as fast as it can: past its budget it gets
    rate_limited errors (nothing is carried out), switches are at most two a second, and another
    client's frames keep coming, gap-free, at the source rate."""
    async with websockets.connect(URI.format(port), max_queue=None) as watcher, \
            websockets.connect(URI.format(port), max_queue=None) as flooder:
        await next_of(watcher, "hello")
        await next_of(flooder, "hello")
        seqs, replies = [], {}

        async def watch(until):
            while time.monotonic() < until:
                try:
                    msg = await recv_json(watcher, max(0.01, until - time.monotonic()))
                except asyncio.TimeoutError:
                    break
                if msg["op"] == "frame":
                    seqs.append((time.monotonic(), msg["seq"]))

        # The stream's rate on this machine right now, before the flood: under a sanitizer on a
        # loaded machine legikd may not hold 120 Hz at all, and the check is that the flood does
        # not slow the other client, not that the machine is fast.
        await watch(time.monotonic() + 1.0)
        baseline = (seqs[-1][1] - seqs[0][1]) / (seqs[-1][0] - seqs[0][0]) if len(seqs) > 1 and seqs[-1][0] > seqs[0][0] else 0.0
        check(baseline > 0, f"the other client gets frames before the flood ({len(seqs)} in 1 s)")
        seqs.clear()
        t0 = time.monotonic()
        watching = asyncio.create_task(watch(t0 + 4.0))
        for i in range(requests):
            if i % 2:
                await flooder.send(json.dumps({"op": "speed", "speed": 1}))
            else:
                await flooder.send(json.dumps({"op": "set_algorithm", "algorithm": ("ccd", "fabrik")[(i // 2) % 2]}))
        got = 0
        while got < requests:
            msg = await recv_json(flooder, 10)
            if msg["op"] in ("frame", "subjects"):  # frames and announcements are not replies
                continue
            got += 1
            key = msg.get("code", msg["op"])
            replies[key] = replies.get(key, 0) + 1
        flood_s = time.monotonic() - t0
        await watching
        limited = replies.get("rate_limited", 0)
        switched = replies.get("algorithms", 0)
        print(f"figures: control flood of {requests} messages in {flood_s:.2f} s: replies {replies}", flush=True)
        check(limited > 0 and limited + switched + replies.get("replay", 0) == requests,
              f"every control message answered; past the budget with rate_limited ({replies})")
        check(switched <= 1 + 40 // 2 + int(flood_s / 0.5) + 1,
              f"at most one switch per 500 ms ({switched} switches in {flood_s:.2f} s)")
        during = [s for t, s in seqs if t0 + 0.5 <= t <= t0 + 3.5]
        gaps = sum(1 for a, b in zip(during, during[1:]) if b != a + 1)
        rate = (len(during) - 1) / 3.0 if during else 0.0
        check(gaps == 0 and rate > 0.8 * min(120.0, baseline),
              f"another client's frames stay gap-free at the source rate, 120 Hz or what the stream "
              f"reached just before the flood ({rate:.0f} frames/s against {baseline:.0f}, {gaps} gaps)")
    m = get(port, "/metrics")
    value = next((float(l.split()[1]) for l in m.splitlines() if l.startswith("legik_client_rate_limited_total ")), 0)
    check(value == limited, f"legik_client_rate_limited_total counts them ({value:.0f} of {limited})")


async def client_limit(port):
    clients = []
    try:
        for _ in range(MAX_CLIENTS):
            ws = await websockets.connect(URI.format(port))
            await next_of(ws, "hello")
            clients.append(ws)
        status = None
        try:
            extra = await websockets.connect(URI.format(port))
            await extra.close()
        except websockets.InvalidStatusCode as e:
            status = e.status_code
        check(status == 503, f"client {MAX_CLIENTS + 1} of max_clients {MAX_CLIENTS} gets HTTP 503 (got {status})")
        await clients.pop().close()
        await wait_for_clients(port, MAX_CLIENTS - 1)
        ws = await websockets.connect(URI.format(port))
        clients.append(ws)
        check((await next_of(ws, "hello"))["op"] == "hello", "a freed slot takes a new client")
    finally:
        for ws in clients:
            await ws.close()


def raw_request(port, host, path="/", upgrade=False, timeout=5):
    """One HTTP/1.1 request with this Host header on a raw socket; returns (status, body)."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as c:
        extra = ("Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\n"
                 "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n") if upgrade else "Connection: close\r\n"
        c.sendall(f"GET {path} HTTP/1.1\r\nHost: {host}\r\n{extra}\r\n".encode())
        data = b""
        while True:
            chunk = c.recv(65536)
            if not chunk:
                break
            data += chunk
            if upgrade and b"\r\n\r\n" in data:
                break
    head, _, body = data.partition(b"\r\n\r\n")
    status = int(head.split()[1]) if head else None
    return status, body.decode(errors="replace")


def metric_value(port, name):
    for line in get(port, "/metrics").splitlines():
        if line.startswith(name + " "):
            return float(line.split()[1])
    return None


def closed_by_server(c, within):
    """True when the server closes `c` (recv returns EOF or a reset) within `within` seconds."""
    c.settimeout(within)
    try:
        return c.recv(1) == b""
    except ConnectionResetError:
        return True
    except socket.timeout:
        return False


def http_front_door(legikd, scratch):
    scratch = os.path.join(scratch, "front_door")
    os.makedirs(scratch, exist_ok=True)
    config = os.path.join(scratch, "legikd.json")
    with open(config, "w") as f:
        json.dump({"source": {"kind": "synthetic", "synthetic": {"rate_hz": 120, "seconds": 10}},
                   "outputs": {"listen": "127.0.0.1:0", "allowed_hosts": ["mocap-pc.lab"],
                               "max_http_connections": 6, "max_http_per_address": 4},
                   "logging": {"level": "warn", "status_interval_s": 0}}, f)
    proc, port = start([legikd, "--config", config], stderr=open(os.path.join(scratch, "legikd.log"), "w"))
    idle = []
    try:
        status, body = raw_request(port, "attacker.example")
        check(status == 421 and "allowed_hosts" in body, f"Host attacker.example: 421 naming the fix ({status} {body.strip()})")
        status, _ = raw_request(port, "attacker.example:8080", "/stream", upgrade=True)
        check(status == 421, f"a WebSocket upgrade for Host attacker.example: 421 ({status})")
        check(raw_request(port, "mocap-pc.lab")[0] == 200, "a configured Host name is served")
        check(raw_request(port, f"127.0.0.1:{port}")[0] == 200, "the listen address is served")
        check(raw_request(port, "localhost")[0] == 200, "localhost is served")
        check(metric_value(port, "legik_http_rejected_host_total") == 2, "both refusals counted")
        # Slowloris: four connections from this address that never finish their request.
        t0 = time.monotonic()
        for _ in range(4):
            c = socket.create_connection(("127.0.0.1", port), timeout=5)
            c.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            idle.append(c)
        time.sleep(0.2)
        fifth = socket.create_connection(("127.0.0.1", port), timeout=5)
        check(closed_by_server(fifth, 2.0), "a fifth connection from the same address is closed at once")
        fifth.close()
        # The request timeout (10 s) closes every unfinished request, however slowly it trickles.
        idle[0].sendall(b"X-Slow: 1")
        closed = [closed_by_server(c, max(0.1, 12.5 - (time.monotonic() - t0))) for c in idle]
        took = time.monotonic() - t0
        check(all(closed) and took < 12.5, f"unfinished requests are closed after the 10 s timeout ({took:.1f} s)")
        check(metric_value(port, "legik_http_connections_rejected_total") >= 1, "the closed connection is counted")
        check(raw_request(port, "127.0.0.1")[0] == 200, "new requests are served once the slow ones are gone")
        check(proc.poll() is None, "legikd is still running after the front-door faults")
    finally:
        for c in idle:
            c.close()
        terminate(proc)
    check(proc.returncode == 0, f"legikd exits 0 on SIGTERM after the front-door faults (got {proc.returncode})")


def terminate(proc):
    """SIGTERM, then SIGKILL after 10 s."""
    if proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


async def run(legikd, scratch):
    proc, port = start_legikd(legikd, scratch)
    try:
        for name, test in (("oversize", oversize(port)), ("malformed", malformed(port)),
                           ("flood", flood(port)), ("churn", churn(port, proc)),
                           ("never_reader", never_reader(port, proc)),
                           ("never_reader_at_max", never_reader_at_max(port)),
                           ("control_flood", control_flood(port)),
                           ("client_limit", client_limit(port))):
            try:
                await asyncio.wait_for(test, 90)
            except (asyncio.TimeoutError, OSError, websockets.WebSocketException) as e:
                check(False, f"{name}: {type(e).__name__} {e}")
        check(proc.poll() is None, "legikd is still running after every fault")
    finally:
        terminate(proc)
    check(proc.returncode == 0, f"legikd exits 0 on SIGTERM after the faults (got {proc.returncode})")


def main():
    asyncio.run(run(sys.argv[1], sys.argv[2]))
    http_front_door(sys.argv[1], sys.argv[2])
    finish("WebSocket fault")


if __name__ == "__main__":
    main()

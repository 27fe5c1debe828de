#!/usr/bin/python3
"""End-to-end check of legikd's NATS output against Debian's nats-server, read by a client that
is not legikd's code: the NATS text protocol (CONNECT, SUB, PUB, MSG, PING/PONG) spoken over a
socket here. A bounded replay: every frame arrives once, in order, equal to what a WebSocket
client gets; hello answers a request; stats arrive. The broker killed and restarted on the same
port: the WebSocket stream keeps going and NATS delivery resumes within 2 s; /metrics counts
drops and the reconnect. No broker at start: legikd serves WebSocket and connects when the
broker appears. A fake broker that accepts and never answers: legikd serves and retries. A fake
broker that completes the handshake and then never reads (a stalled broker): memory stays flat,
drops are counted, WebSocket keeps going. Bad outputs.nats values exit 2 naming their JSON path.

usage: e2e_nats.py LEGIKD SCRATCH_DIR
Everything listens on 127.0.0.1; ports come from the kernel; every wait is bounded.
"""
import asyncio
import json
import os
import shutil
import socket
import subprocess
import sys
import threading
import time

import websockets

from legikd_harness import check, collect_frames, finish, http_get, metric, rss_kib, start

PREFIX = "legik.e2e"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_broker(port, scratch):
    proc = subprocess.Popen(["nats-server", "-a", "127.0.0.1", "-p", str(port)],
                            stdout=subprocess.DEVNULL, stderr=open(os.path.join(scratch, "nats-server.log"), "a"))
    end = time.monotonic() + 10
    while time.monotonic() < end:
        try:
            socket.create_connection(("127.0.0.1", port), 0.2).close()
            return proc
        except OSError:
            time.sleep(0.05)
    proc.kill()
    raise SystemExit("nats-server did not listen within 10 s")


class NatsClient(threading.Thread):
    """The NATS text protocol, client side: subscriptions, requests, PING -> PONG; every MSG kept
    with its arrival time (time.time_ns)."""

    def __init__(self, port):
        super().__init__(daemon=True)
        self.sock = socket.create_connection(("127.0.0.1", port), 5)
        self.sock.settimeout(0.2)
        self.buf = b""
        self.msgs = []  # (subject, reply, payload bytes, arrival ns)
        self.lock = threading.Lock()
        self.pongs = 0
        self.closed = False
        self.stop = False
        info = self.read_line(5)
        if not info.startswith(b"INFO "):
            raise SystemExit(f"nats-server sent {info!r} first")
        self.send(b'CONNECT {"verbose":false,"pedantic":false,"name":"e2e_nats.py"}\r\n')

    def send(self, data):
        self.sock.sendall(data)

    def _receive(self):
        """Appends what the socket has (nothing on a socket timeout) to the buffer."""
        try:
            chunk = self.sock.recv(65536)
        except socket.timeout:
            return
        if not chunk:
            raise ConnectionError("nats-server closed the connection")
        self.buf += chunk

    def read_line(self, seconds):
        end = time.monotonic() + seconds
        while b"\r\n" not in self.buf:
            if time.monotonic() > end:
                raise TimeoutError("no line from nats-server")
            self._receive()
        line, self.buf = self.buf.split(b"\r\n", 1)
        return line

    def read_bytes(self, n):
        while len(self.buf) < n + 2:
            self._receive()
        data, self.buf = self.buf[:n], self.buf[n + 2:]
        return data

    def run(self):
        try:
            while not self.stop:
                try:
                    line = self.read_line(0.5)
                except TimeoutError:
                    continue
                if line.startswith(b"MSG "):
                    parts = line.split()
                    subject, size = parts[1].decode(), int(parts[-1])
                    reply = parts[3].decode() if len(parts) == 5 else None
                    payload = self.read_bytes(size)
                    with self.lock:
                        self.msgs.append((subject, reply, payload, time.time_ns()))
                elif line == b"PING":
                    self.send(b"PONG\r\n")
                elif line == b"PONG":
                    self.pongs += 1
                elif line.startswith(b"-ERR"):
                    print(f"nats-server: {line.decode()}", flush=True)
        except (ConnectionError, OSError):
            self.closed = True

    def sync(self, seconds=5):
        """PING and wait for the PONG: the server has taken every SUB sent before it."""
        want = self.pongs + 1
        self.send(b"PING\r\n")
        end = time.monotonic() + seconds
        while self.pongs < want and time.monotonic() < end:
            time.sleep(0.01)
        return self.pongs >= want

    def taken(self, subject):
        with self.lock:
            return [m for m in self.msgs if m[0] == subject]

    def wait_for(self, subject, count, seconds):
        end = time.monotonic() + seconds
        while len(self.taken(subject)) < count and time.monotonic() < end:
            time.sleep(0.01)
        return self.taken(subject)

    def close(self):
        self.stop = True
        self.sock.close()


def connect_client(port):
    c = NatsClient(port)
    c.start()
    c.send(f"SUB {PREFIX}.frame 1\r\nSUB {PREFIX}.stats 2\r\nSUB _INBOX.e2e 3\r\n".encode())
    if not c.sync():
        raise SystemExit("no PONG from nats-server")
    return c


def write_config(scratch, name, nats, synthetic, loop):
    path = os.path.join(scratch, name)
    with open(path, "w") as f:
        json.dump({"source": {"kind": "synthetic", "loop": loop, "synthetic": synthetic},
                   "outputs": {"listen": "127.0.0.1:0", "nats": nats},
                   "logging": {"level": "info", "status_interval_s": 0}}, f)
    return path


async def ws_frames(port, seconds, out, hello_out=None):
    """Reads frames from the WebSocket stream for `seconds` into `out` (a list)."""
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["legik.v1"]) as ws:
        hello = json.loads(await asyncio.wait_for(ws.recv(), 5))
        if hello_out is not None:
            hello_out.append(hello)
        out.extend(await collect_frames(ws, seconds))


def consecutive(seqs):
    return all(b == a + 1 for a, b in zip(seqs, seqs[1:]))


def bounded_replay(legikd, scratch, broker_port):
    """3 s at 120 Hz, no loop: every frame on NATS once, in order, equal to the WebSocket's."""
    client = connect_client(broker_port)
    config = write_config(scratch, "bounded.json", {"url": f"nats://127.0.0.1:{broker_port}",
                                                    "subject_prefix": PREFIX},
                          {"rate_hz": 120, "seconds": 3}, False)
    proc, port = start([legikd, "--config", config], stderr=open(os.path.join(scratch, "bounded.log"), "w"))
    try:
        ws, hello = [], []
        asyncio.run(ws_frames(port, 4.5, ws, hello))
        _, _, text = http_get(port, "/metrics")
        published = int(metric(text, "legik_frames_published_total"))
        got = client.wait_for(f"{PREFIX}.frame", published, 3)
        frames = [json.loads(m[2]) for m in got]
        seqs = [f["seq"] for f in frames]
        check(published >= 300, f"the bounded replay published its frames ({published})")
        check(len(frames) == published, f"every frame arrived on NATS once ({len(frames)} of {published})")
        check(seqs == list(range(published)), "NATS frames in order, seq 0.. consecutive")
        check(all(f["op"] == "frame" for f in frames), "each NATS message is a legik/1 frame")
        by_seq = {f["seq"]: f for f in frames}
        same = [f == by_seq.get(f["seq"]) for f in ws]
        check(len(ws) > 100 and all(same), f"NATS frames equal the WebSocket's ({sum(same)} of {len(ws)} compared)")
        # hello by request-reply, equal to the WebSocket's
        client.send(f"PUB {PREFIX}.hello _INBOX.e2e 0\r\n\r\n".encode())
        replies = client.wait_for("_INBOX.e2e", 1, 3)
        check(len(replies) == 1 and json.loads(replies[0][2]) == hello[0], "hello request answered with the WebSocket hello")
        stats = client.wait_for(f"{PREFIX}.stats", 1, 3)
        check(len(stats) >= 1 and json.loads(stats[0][2])["op"] == "stats", "stats published once a second")
        check(metric(text, "legik_nats_connected") == 1, "/metrics: legik_nats_connected 1")
    finally:
        proc.terminate()
        proc.wait(10)
        client.close()


def broker_restart(legikd, scratch, broker_port, broker):
    """Kill and restart the broker mid-stream: WebSocket keeps going; NATS resumes within 2 s."""
    config = write_config(scratch, "restart.json", {"url": f"nats://127.0.0.1:{broker_port}",
                                                    "subject_prefix": PREFIX},
                          {"rate_hz": 120, "seconds": 10}, True)
    proc, port = start([legikd, "--config", config], stderr=open(os.path.join(scratch, "restart.log"), "w"))
    client = connect_client(broker_port)
    ws = []
    reader = threading.Thread(target=lambda: asyncio.run(ws_frames(port, 6.0, ws)), daemon=True)
    reader.start()
    try:
        before = client.wait_for(f"{PREFIX}.frame", 60, 3)
        check(len(before) >= 60, "NATS frames before the broker goes away")
        broker.kill()
        broker.wait(5)
        client.close()
        time.sleep(1.0)
        broker = start_broker(broker_port, scratch)
        restarted = time.monotonic()
        client = connect_client(broker_port)
        first = client.wait_for(f"{PREFIX}.frame", 1, 5)
        resumed = time.monotonic() - restarted
        check(len(first) >= 1 and resumed <= 2.0, f"NATS delivery resumed {resumed:.2f} s after the restart (<= 2 s)")
        reader.join(10)
        seqs = [f["seq"] for f in ws]
        check(len(ws) > 500 and consecutive(seqs),
              f"the WebSocket client got frames throughout, seq gap-free ({len(ws)} frames)")
        time.sleep(1.2)  # a tick: the counters reach /metrics
        _, _, text = http_get(port, "/metrics")
        check((metric(text, "legik_nats_dropped_total") or 0) > 0,
              f"/metrics counts frames dropped while away ({metric(text, 'legik_nats_dropped_total')})")
        check((metric(text, "legik_nats_reconnects_total") or 0) >= 1, "/metrics counts the reconnect")
        check(metric(text, "legik_nats_connected") == 1, "/metrics: connected again")
        check('output="nats"' in text, "/metrics lists the nats output")
    finally:
        proc.terminate()
        proc.wait(10)
        client.close()
    log = open(os.path.join(scratch, "restart.log")).read()
    check(log.count("NATS: disconnected") == 1, "the disconnect is logged once")
    return broker


def hello_requests_at_shutdown(legikd, scratch, broker_port):
    """SIGTERM while hello requests keep coming: legikd answers them until it goes, exits 0, and
    no request callback runs on a freed publisher (the ASan build reports one if it does)."""
    client = connect_client(broker_port)
    config = write_config(scratch, "shutdown.json", {"url": f"nats://127.0.0.1:{broker_port}",
                                                     "subject_prefix": PREFIX},
                          {"rate_hz": 120, "seconds": 10}, True)
    log_path = os.path.join(scratch, "shutdown.log")
    proc, port = start([legikd, "--config", config], stderr=open(log_path, "w"))
    stop = threading.Event()

    def flood():  # bounded: at most 20000 requests, stops with the event
        for _ in range(200):
            if stop.is_set():
                return
            try:
                client.send(f"PUB {PREFIX}.hello _INBOX.e2e 0\r\n\r\n".encode() * 100)
            except OSError:
                return
            time.sleep(0.002)

    sender = threading.Thread(target=flood, daemon=True)
    try:
        check(len(client.wait_for(f"{PREFIX}.frame", 10, 5)) >= 10, "shutdown: frames on NATS before the requests")
        sender.start()
        answered = client.wait_for("_INBOX.e2e", 50, 5)
        check(len(answered) >= 50, f"shutdown: hello requests answered while they flood in ({len(answered)})")
        proc.terminate()
        code = proc.wait(10)
        check(code == 0, f"shutdown: legikd exits 0 on SIGTERM with hello requests in flight (exit {code})")
    finally:
        stop.set()
        sender.join(5)
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
        client.close()
    log = open(log_path).read()
    check("ERROR: AddressSanitizer" not in log and "did not report the connection closed" not in log,
          "shutdown: no request callback after the publisher is gone, the close waited for it")


def no_broker_at_start(legikd, scratch):
    """No broker: legikd starts and serves; it connects when the broker appears."""
    broker_port = free_port()
    t0 = time.monotonic()
    proc, port = start([legikd, "--synthetic", "--listen", "127.0.0.1:0", "--nats", f"nats://127.0.0.1:{broker_port}"],
                       stderr=open(os.path.join(scratch, "nobroker.log"), "w"))
    broker = None
    client = None
    try:
        check(time.monotonic() - t0 < 10, "legikd starts without a broker")
        ws = []
        asyncio.run(ws_frames(port, 1.0, ws))
        check(len(ws) > 50, f"and serves WebSocket meanwhile ({len(ws)} frames in 1 s)")
        broker = start_broker(broker_port, scratch)
        client = NatsClient(broker_port)
        client.start()
        client.send(b"SUB legik.> 1\r\n")
        client.sync()
        end = time.monotonic() + 3
        frames = []
        while time.monotonic() < end and not frames:
            with client.lock:
                frames = [m for m in client.msgs if m[0].endswith(".frame")]
            time.sleep(0.02)
        check(bool(frames), "frames on NATS within 3 s of the broker appearing")
        if frames:
            check(frames[0][0].startswith("legik.") and frames[0][0].count(".") == 3,
                  f"default subject legik.<host>.<session>.frame ({frames[0][0]})")
    finally:
        proc.terminate()
        proc.wait(10)
        if client:
            client.close()
        if broker:
            broker.kill()
            broker.wait(5)


class FakeBroker(threading.Thread):
    """A TCP listener on 127.0.0.1 for faults: `silent` accepts and never sends (no INFO);
    `stall` sends INFO, answers the client's first PING, then never reads again (small receive
    buffer). Counts the connections it accepted; runs until close()."""

    def __init__(self, mode):
        super().__init__(daemon=True)
        self.mode = mode
        self.server = socket.socket()
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # inherited by accepted sockets
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(8)
        self.server.settimeout(0.2)
        self.port = self.server.getsockname()[1]
        self.accepted = 0
        self.conns = []
        self.done = threading.Event()

    def run(self):
        while not self.done.is_set():
            try:
                conn, _ = self.server.accept()
            except socket.timeout:
                continue
            except OSError:
                return
            self.accepted += 1
            self.conns.append(conn)
            if self.mode == "stall":
                self.handshake(conn)

    def handshake(self, conn):
        conn.settimeout(5)
        conn.sendall(b'INFO {"server_id":"fake","version":"2.9.0","proto":1,"max_payload":1048576}\r\n')
        seen = b""
        try:
            while b"PING\r\n" not in seen and len(seen) < 65536:
                chunk = conn.recv(4096)
                if not chunk:
                    return
                seen += chunk
            conn.sendall(b"PONG\r\n")
        except OSError:
            pass

    def close(self):
        self.done.set()
        self.server.close()
        for c in self.conns:
            c.close()


def silent_broker(legikd, scratch):
    """A listener that accepts and never speaks NATS: legikd starts, serves, and dials it again;
    when a real broker takes the port over, frames arrive on it."""
    fake = FakeBroker("silent")
    fake.start()
    broker_port = fake.port
    proc, port = start([legikd, "--synthetic", "--listen", "127.0.0.1:0", "--nats", f"nats://127.0.0.1:{broker_port}"],
                       stderr=open(os.path.join(scratch, "silent.log"), "w"))
    broker = None
    client = None
    try:
        ws = []
        asyncio.run(ws_frames(port, 1.0, ws))
        check(len(ws) > 50, f"silent broker: legikd serves WebSocket ({len(ws)} frames in 1 s)")
        end = time.monotonic() + 10
        while time.monotonic() < end and fake.accepted < 3:
            time.sleep(0.1)
        # libnats closes a connection whose server never sends INFO (2 s handshake timeout) and
        # does not dial it again by itself; legikd does (server/nats_publisher.cpp).
        check(fake.accepted >= 3, f"silent broker: legikd dials again ({fake.accepted} connections in 10 s)")
        _, _, text = http_get(port, "/metrics")
        check(metric(text, "legik_nats_connected") == 0, "silent broker: /metrics legik_nats_connected 0")
        check(proc.poll() is None, "silent broker: legikd still running")
        fake.close()
        fake.join(5)  # its accept() holds the listening socket until it returns
        broker = start_broker(broker_port, scratch)
        client = NatsClient(broker_port)
        client.start()
        client.send(b"SUB legik.> 1\r\n")
        client.sync()
        t0 = time.monotonic()
        frames = []
        while time.monotonic() - t0 < 6 and not frames:
            with client.lock:
                frames = [m for m in client.msgs if m[0].endswith(".frame")]
            time.sleep(0.02)
        check(bool(frames), "silent broker replaced by a real one: frames on NATS within 6 s")
        print(f"figures: silent broker: {fake.accepted} connection(s) from legikd in 10 s; first frame on the "
              f"real broker {time.monotonic() - t0:.2f} s after it listened", flush=True)
    finally:
        proc.terminate()
        check(proc.wait(10) == 0, "silent broker: legikd exits 0 on SIGTERM")
        fake.close()
        if client:
            client.close()
        if broker:
            broker.kill()
            broker.wait(5)


def stalled_broker(legikd, scratch):
    """A broker that stops reading after the handshake: legikd's memory stays bounded, the frames
    it cannot hand to the client are counted as drops, the WebSocket stream is unaffected."""
    fake = FakeBroker("stall")
    fake.start()
    # 1000 Hz: the frames outgrow the kernel's socket buffers (a few MB on loopback) within seconds.
    config = write_config(scratch, "stall.json", {"url": f"nats://127.0.0.1:{fake.port}"},
                          {"rate_hz": 1000, "seconds": 10}, True)
    proc, port = start([legikd, "--config", config], stderr=open(os.path.join(scratch, "stall.log"), "w"))
    try:
        ws = []
        asyncio.run(ws_frames(port, 3.0, ws))  # the socket buffers fill meanwhile
        rss_early = rss_kib(proc)
        asyncio.run(ws_frames(port, 4.0, ws))
        rss_late = rss_kib(proc)
        check(len(ws) > 3000, f"stalled broker: WebSocket frames keep coming ({len(ws)} in 7 s at 1000 Hz)")
        _, _, text = http_get(port, "/metrics")
        dropped = metric(text, "legik_nats_dropped_total") or 0
        published = metric(text, "legik_frames_published_total") or 0
        check(dropped > 0, f"stalled broker: drops counted ({dropped:.0f} of {published:.0f} frames)")
        check(rss_late - rss_early < 4096, f"stalled broker: RSS flat ({rss_early} -> {rss_late} KiB, < 4096 KiB)")
        check(proc.poll() is None, "stalled broker: legikd still running")
        print(f"figures: stalled broker: {dropped:.0f} of {published:.0f} frames dropped for NATS; RSS "
              f"{rss_early} KiB at 3 s, {rss_late} KiB at 7 s; {fake.accepted} connection(s)", flush=True)
    finally:
        proc.terminate()
        check(proc.wait(10) == 0, "stalled broker: legikd exits 0 on SIGTERM (the NATS thread does not hold it)")
        fake.close()


def bad_configs(legikd, scratch):
    cases = [({"url": "http://127.0.0.1:4222"}, "/outputs/nats/url"),
             ({"url": "nats://10.1.2.3:4222"}, "/outputs/nats/url"),
             ({"subject_prefix": "a b"}, "/outputs/nats/subject_prefix"),
             ({"rate_hz": 7}, "/outputs/nats/rate_hz"),
             ({"user": "u"}, "/outputs/nats/password"),
             ({"queue": 0}, "/outputs/nats/queue"),
             ({"colour": 1}, "/outputs/nats/colour")]
    for nats, path in cases:
        config = write_config(scratch, "bad.json", nats, {"rate_hz": 120, "seconds": 2}, True)
        r = subprocess.run([legikd, "--config", config], capture_output=True, timeout=20)
        check(r.returncode == 2 and path in r.stderr.decode(), f"{json.dumps(nats)}: exit 2 naming {path}")


def main():
    legikd, scratch = sys.argv[1], sys.argv[2]
    os.makedirs(scratch, exist_ok=True)
    if shutil.which("nats-server") is None:
        raise SystemExit("nats-server is not installed (tools/setup.sh --test)")
    bad_configs(legikd, scratch)
    broker_port = free_port()
    broker = start_broker(broker_port, scratch)
    try:
        bounded_replay(legikd, scratch, broker_port)
        hello_requests_at_shutdown(legikd, scratch, broker_port)
        broker = broker_restart(legikd, scratch, broker_port, broker)
    finally:
        broker.kill()
        broker.wait(5)
    no_broker_at_start(legikd, scratch)
    silent_broker(legikd, scratch)
    stalled_broker(legikd, scratch)
    finish("NATS")


if __name__ == "__main__":
    main()

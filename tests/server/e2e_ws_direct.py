#!/usr/bin/python3
"""The WebSocket byte stream of a real legikd on loopback, read by a strict RFC 6455 parser of
this file's own, while legikd writes frames directly to the socket (outputs.ws_direct, the
default) and Beast answers the client's control frames: every server frame is unmasked, final,
a text or a pong; every text is a JSON message, frames keep their seq without a gap (or with gaps
counted as drops when the client is slow), and every ping is answered by a pong with its payload,
in order. Four clients at once, 360 Hz:
  pinger      pings every 5 ms with a fresh payload and reads at once;
  slow        a 4 KiB receive buffer (8 KiB send buffer at legikd), reads 2 KiB every 20 ms
              and pings every 50 ms: its writes go back and forth between the direct path and
              Beast's queue, which drops its oldest frames;
  silent      sends nothing after the handshake: is pinged within the keep-alive interval
              (1 s here), answers and stays connected;
  mute        sends nothing and answers nothing: is dropped after two intervals.
The same again with --ws-direct false (every write through Beast). Then python3-websockets
clients (keepalive pings of their own) read 2 s of frames. Every wait is bounded.

usage: e2e_ws_direct.py LEGIKD SCRATCH_DIR
"""
import asyncio
import json
import os
import socket
import struct
import sys
import threading
import time

import websockets

from legikd_harness import check, finish, raw_ws_upgrade, start

KEEPALIVE_S = 1.0


def start_legikd(legikd, scratch, direct):
    os.makedirs(scratch, exist_ok=True)
    config = os.path.join(scratch, f"legikd-{direct}.json")
    with open(config, "w") as f:
        json.dump({"source": {"kind": "synthetic", "synthetic": {"rate_hz": 360, "seconds": 10}},
                   "outputs": {"listen": "127.0.0.1:0", "ws_keepalive_s": KEEPALIVE_S, "ws_queue": 8,
                               "ws_sndbuf": 8192},
                   "logging": {"level": "info", "status_interval_s": 0}}, f)
    return start([legikd, "--config", config, "--ws-direct", direct],
                 stderr=open(os.path.join(scratch, f"legikd-{direct}.log"), "w"))


def client_frame(opcode, payload):
    """A masked, final client frame (payload < 126 bytes)."""
    mask = os.urandom(4)
    return bytes([0x80 | opcode, 0x80 | len(payload)]) + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload))


class Reader:
    """Parses the server's byte stream strictly; raises AssertionError on the first bad byte."""

    def __init__(self, name):
        self.name = name
        self.buf = b""
        self.texts = 0
        self.frames = 0
        self.last_seq = None
        self.gaps = 0
        self.pings_sent = []    # payloads, in order
        self.pongs = 0
        self.server_pings = []  # payloads of the server's pings
        self.closed = False
        self.error = None

    def feed(self, data):
        self.buf += data
        while True:
            if len(self.buf) < 2:
                return
            b0, b1 = self.buf[0], self.buf[1]
            if b1 & 0x80:
                raise AssertionError(f"{self.name}: a masked server frame")
            if b0 & 0x70:
                raise AssertionError(f"{self.name}: reserved bits set (0x{b0:02x})")
            n, at = b1 & 0x7F, 2
            if n == 126:
                if len(self.buf) < 4:
                    return
                n, at = struct.unpack(">H", self.buf[2:4])[0], 4
            elif n == 127:
                if len(self.buf) < 10:
                    return
                n, at = struct.unpack(">Q", self.buf[2:10])[0], 10
            if len(self.buf) < at + n:
                return
            payload, self.buf = self.buf[at:at + n], self.buf[at + n:]
            self.on_frame(b0 & 0x80, b0 & 0x0F, payload)

    def on_frame(self, fin, opcode, payload):
        if not fin:
            raise AssertionError(f"{self.name}: a fragmented server frame (opcode {opcode})")
        if opcode == 1:
            msg = json.loads(payload.decode("utf-8"))  # raises on a torn or mixed message
            self.texts += 1
            if msg.get("op") == "frame":
                self.frames += 1
                if self.last_seq is not None and msg["seq"] != self.last_seq + 1:
                    if msg["seq"] <= self.last_seq:
                        raise AssertionError(f"{self.name}: seq {msg['seq']} after {self.last_seq}")
                    self.gaps += msg["seq"] - self.last_seq - 1
                self.last_seq = msg["seq"]
        elif opcode == 10:
            if not self.pings_sent or self.pings_sent[0] != payload:
                raise AssertionError(f"{self.name}: pong {payload!r} does not answer the oldest ping")
            self.pings_sent.pop(0)
            self.pongs += 1
        elif opcode == 9:
            self.server_pings.append(payload)
        elif opcode == 8:
            self.closed = True
        else:
            raise AssertionError(f"{self.name}: opcode {opcode} from the server")


def run_client(port, name, seconds, ping_every=None, rcvbuf=None, read_bytes=65536, read_pause=0.0,
               answer_pings=True, send_nothing=False):
    """One raw client for `seconds` (or until the server closes); returns its Reader."""
    r = Reader(name)
    try:
        sock, rest = raw_ws_upgrade(port, rcvbuf)
        r.feed(rest)
        sock.settimeout(0.2)
        end = time.monotonic() + seconds
        next_ping = time.monotonic()
        k = 0
        while time.monotonic() < end:
            # The last second only reads: every ping sent must have its pong by the end.
            if (ping_every is not None and not send_nothing and time.monotonic() >= next_ping
                    and time.monotonic() < end - 1.0):
                payload = f"{name}-{k}".encode()
                k += 1
                r.pings_sent.append(payload)
                sock.sendall(client_frame(9, payload))
                next_ping += ping_every
            try:
                data = sock.recv(read_bytes)
            except socket.timeout:
                continue
            if not data:
                r.closed = True
                break
            before = len(r.server_pings)
            r.feed(data)
            if answer_pings and not send_nothing:
                for p in r.server_pings[before:]:
                    sock.sendall(client_frame(10, p))
            if read_pause:
                time.sleep(read_pause)
        sock.close()
    except (AssertionError, ValueError, OSError) as e:
        r.error = f"{type(e).__name__}: {e}"
    return r


def byte_stream(legikd, scratch, direct):
    proc, port = start_legikd(legikd, scratch, direct)
    try:
        results = {}
        specs = {
            "pinger": dict(seconds=4.0, ping_every=0.005),
            "slow": dict(seconds=4.0, ping_every=0.05, rcvbuf=4096, read_bytes=2048, read_pause=0.02),
            "silent": dict(seconds=4.5, ping_every=None),  # answers the server's pings only
            "mute": dict(seconds=4.0, ping_every=None, answer_pings=False, send_nothing=True),
        }
        threads = [threading.Thread(target=lambda n=n, s=s: results.__setitem__(n, run_client(port, n, **s)))
                   for n, s in specs.items()]
        for t in threads:
            t.start()
        for t in threads:
            t.join(30)
        for name in specs:
            r = results.get(name)
            check(r is not None and r.error is None, f"[direct {direct}] {name}: every byte parses "
                  f"({r.error if r else 'no result'}; {r.texts if r else 0} messages)")
        p, s, q, m = (results[n] for n in ("pinger", "slow", "silent", "mute"))
        # Its reads share one Python process with three other clients: on a loaded machine (an
        # ASan legikd, parallel tests) it falls behind its 8 KiB send buffer and 8-frame queue and
        # loses frames (drop-oldest, 10 % in one CI run), so the checks are order and the bytes.
        check(p.frames > 700, f"[direct {direct}] pinger: {p.frames} frames in order, {p.gaps} dropped for it")
        check(p.pongs > 200 and not p.pings_sent,
              f"[direct {direct}] pinger: {p.pongs} pongs, each with its ping's payload, in order "
              f"({len(p.pings_sent)} unanswered at the end)")
        check(s.frames > 50 and s.gaps > 0 and s.pongs >= 5,
              f"[direct {direct}] slow: {s.frames} frames, {s.gaps} dropped for it (its queue was full), "
              f"{s.pongs} pongs in order")
        check(len(q.server_pings) >= 2 and not q.closed and q.frames > 700,
              f"[direct {direct}] silent: pinged {len(q.server_pings)} times in 4 s (keep-alive {KEEPALIVE_S} s), "
              f"answered, still connected ({q.frames} frames)")
        check(m.closed, f"[direct {direct}] mute: dropped within 4 s (2 x {KEEPALIVE_S} s keep-alive; "
              f"pinged {len(m.server_pings)} times, {m.frames} frames before)")
        check(proc.poll() is None, f"[direct {direct}] legikd still runs")
    finally:
        proc.terminate()
        proc.wait(10)
    with open(os.path.join(scratch, f"legikd-{direct}.log")) as f:
        log = f.read()
    check("nothing received for 2.0 s: dropped" in log, f"[direct {direct}] the log names the dropped mute client")


async def library_clients(legikd, scratch):
    """python3-websockets clients, which ping every 0.1 s here and check each pong themselves."""
    proc, port = start_legikd(legikd, scratch, "true")
    try:
        async def one():
            seqs = []
            async with websockets.connect(f"ws://127.0.0.1:{port}/stream", ping_interval=0.1,
                                          ping_timeout=2) as ws:
                end = time.monotonic() + 2.0
                while time.monotonic() < end:
                    msg = json.loads(await asyncio.wait_for(ws.recv(), 5))
                    if msg["op"] == "frame":
                        seqs.append(msg["seq"])
            return seqs
        got = await asyncio.gather(*(one() for _ in range(4)))
        for seqs in got:
            # A client that falls behind loses its oldest frames (drop-oldest): gaps are allowed,
            # disorder and a closed connection (a lost pong, a protocol error) are not.
            gaps = sum(b - a - 1 for a, b in zip(seqs, seqs[1:]))
            check(len(seqs) > 300 and all(b > a for a, b in zip(seqs, seqs[1:])),
                  f"python3-websockets client (pinging every 0.1 s, pongs checked by the library): "
                  f"{len(seqs)} frames in order over 2 s ({gaps} dropped for it), connection kept")
    finally:
        proc.terminate()
        proc.wait(10)


def main():
    legikd, scratch = sys.argv[1], sys.argv[2]
    for direct in ("true", "false"):
        byte_stream(legikd, scratch, direct)
    asyncio.run(asyncio.wait_for(library_clients(legikd, scratch), 60))
    finish("WebSocket byte stream")


if __name__ == "__main__":
    main()

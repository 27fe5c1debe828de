"""What the legikd process tests share: bounded start-up (the listen line), checks that print
as they go, HTTP GET and /metrics values, and the exit status of a test script."""
import asyncio
import json
import os
import select
import socket
import subprocess
import sys
import time
import urllib.request

FAILURES = []


def check(cond, what):
    """Prints and records one check; returns `cond` so a caller can stop at a failed one."""
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        FAILURES.append(what)
    return cond


def start(cmd, stderr=subprocess.PIPE, env=None, seconds=60):
    """Starts legikd (`cmd`) and waits for its listen line; returns (process, port)."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=stderr, env=env)
    if not select.select([proc.stdout], [], [], seconds)[0]:
        proc.kill()
        raise SystemExit(f"no listen line within {seconds} s from {cmd}")
    line = proc.stdout.readline().decode()
    if not line.startswith("legikd listening on "):
        proc.kill()
        raise SystemExit(f"unexpected first line {line!r} from {cmd}")
    return proc, int(line.split()[-1].rsplit(":", 1)[1])


def raw_ws_upgrade(port, rcvbuf=None):
    """A WebSocket handshake on /stream by hand (the caller may never read the socket again);
    returns (socket, the bytes read past the 101 response)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    if rcvbuf:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    sock.settimeout(5)
    sock.connect(("127.0.0.1", port))
    sock.sendall((f"GET /stream HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
                  "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                  "Sec-WebSocket-Version: 13\r\n\r\n").encode())
    head = b""
    while b"\r\n\r\n" not in head:
        chunk = sock.recv(1)
        if not chunk:
            break
        head += chunk
    check(head.startswith(b"HTTP/1.1 101"), f"a raw upgrade is answered 101 ({head[:30]!r})")
    return sock, head.split(b"\r\n\r\n", 1)[-1] if b"\r\n\r\n" in head else b""


def rss_kib(proc):
    """The resident set of process `proc` in KiB (-1 when /proc does not say)."""
    with open(f"/proc/{proc.pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return -1


def finish(what):
    """Exits 1 when a check failed, else prints that every check of `what` passed."""
    if FAILURES:
        print(f"{len(FAILURES)} check(s) failed", flush=True)
        sys.exit(1)
    print(f"all {what} checks passed", flush=True)


def http_get(port, path):
    """GET http://127.0.0.1:port/path -> (status, content type, body text); 5 s timeout."""
    with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=5) as r:
        return r.status, r.headers.get("Content-Type", ""), r.read().decode()


def metric(text, name):
    """The value of an unlabelled Prometheus sample `name` in /metrics text, or None."""
    for line in text.splitlines():
        if line.startswith(name + " "):
            return float(line.split()[1])
    return None


NETNS_SKIP = 77  # CTest SKIP_RETURN_CODE


def enter_network_namespace(what):
    """Re-runs this script in a new network namespace (its own loopback, multicast routed to it),
    so the multicast test never touches the machine's interfaces. Returns only inside it."""
    if os.environ.get("LEGIK_IN_NETNS") == "1":
        for cmd in (["ip", "link", "set", "lo", "up"], ["ip", "link", "set", "lo", "multicast", "on"],
                    ["ip", "route", "add", "224.0.0.0/4", "dev", "lo"]):
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(f"in the test's network namespace: {' '.join(cmd)}: {r.stderr.strip()}")
        return
    probe = subprocess.run(["unshare", "--net", "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        reason = f"cannot create a network namespace (unshare --net: {probe.stderr.strip() or probe.returncode})"
        if os.environ.get("LEGIK_REQUIRE_NETNS") == "1":
            print(f"FAIL: {reason} and LEGIK_REQUIRE_NETNS=1", flush=True)
            sys.exit(1)
        print(f"SKIP: {reason}; {what} needs one (it sends multicast only on the "
              f"loopback of a namespace of its own)", flush=True)
        sys.exit(NETNS_SKIP)
    env = dict(os.environ, LEGIK_IN_NETNS="1")
    r = subprocess.run(["unshare", "--net", sys.executable, *sys.argv], env=env)
    sys.exit(r.returncode)


async def collect_frames(ws, seconds):
    """The frames a WebSocket client receives for `seconds` (other messages skipped)."""
    frames = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            msg = json.loads(await asyncio.wait_for(ws.recv(), max(0.01, end - time.monotonic())))
        except asyncio.TimeoutError:
            break
        if msg["op"] == "frame":
            frames.append(msg)
    return frames

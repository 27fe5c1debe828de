#!/usr/bin/python3
"""End-to-end check of legikd's VMC output with receivers that are not our code: liblo (Debian's
python3-liblo, the OSC library behind oscdump) decodes the stream: addresses, type tags
`,sfffffff`, bone names, unit quaternions, bundles; raw datagrams are at most 1500 bytes; with
the replay paused, the chain rebuilt from the Hips matches the frame's WebSocket joints within
1 mm. A target that refuses (nothing listens: ICMP port unreachable) is counted and legikd keeps
serving. Config errors name their JSON path.

usage: e2e_vmc.py LEGIKD SCRATCH_DIR
Every wait is bounded; the script kills legikd on any failure. legikd sends to 127.0.0.1 only;
liblo's receiver binds an ephemeral port (liblo has no unicast bind address).
"""
import asyncio
import json
import math
import os
import socket
import subprocess
import sys
import threading
import time

import liblo
import websockets

from legikd_harness import check, finish, http_get, metric, start

BONES = ["Hips", "LeftUpperLeg", "LeftLowerLeg", "LeftFoot", "LeftToes",
         "RightUpperLeg", "RightLowerLeg", "RightFoot", "RightToes"]
PARENT = {"Hips": None, "LeftUpperLeg": "Hips", "LeftLowerLeg": "LeftUpperLeg", "LeftFoot": "LeftLowerLeg",
          "LeftToes": "LeftFoot", "RightUpperLeg": "Hips", "RightLowerLeg": "RightUpperLeg",
          "RightFoot": "RightLowerLeg", "RightToes": "RightFoot"}


class LibloReceiver(threading.Thread):
    """Receives with liblo in its own thread; groups the messages by bundle."""

    def __init__(self):
        super().__init__(daemon=True)
        self.server = liblo.Server()
        self.bundles = []      # each: list of (path, types, args)
        self.loose = []        # messages outside any bundle
        self.current = None
        self.lock = threading.Lock()
        self.stop = False
        self.server.add_bundle_handlers(self.on_start, self.on_end)
        self.server.add_method(None, None, self.on_message)

    def on_start(self, timetag, data):
        self.current = []

    def on_end(self, data):
        with self.lock:
            self.bundles.append(self.current)
        self.current = None

    def on_message(self, path, args, types, src):
        item = (path, types, list(args))
        if self.current is not None:
            self.current.append(item)
        else:
            with self.lock:
                self.loose.append(item)

    def run(self):
        while not self.stop:
            self.server.recv(20)

    def take(self):
        with self.lock:
            b, l = self.bundles, self.loose
            self.bundles, self.loose = [], []
        return b, l


class RawReceiver(threading.Thread):
    """Raw datagrams on 127.0.0.1: their sizes and first bytes."""

    def __init__(self):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.packets = []
        self.stop = False

    def run(self):
        while not self.stop:
            try:
                self.packets.append(self.sock.recv(65536))
            except socket.timeout:
                pass


def closed_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def qrot(q, v):
    x, y, z, w = qmul(qmul(q, (v[0], v[1], v[2], 0.0)), (-q[0], -q[1], -q[2], q[3]))
    return (x, y, z)


def rebuild(bundle):
    """World positions of every bone sent, from the root through the local poses."""
    local = {}
    root = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    for path, _, args in bundle:
        if path == "/VMC/Ext/Root/Pos":
            root = (tuple(args[1:4]), tuple(args[4:8]))
        elif path == "/VMC/Ext/Bone/Pos":
            local[args[0]] = (tuple(args[1:4]), tuple(args[4:8]))
    world = {}
    for b in BONES:
        if b not in local:
            continue
        parent = root if PARENT[b] is None else world.get(PARENT[b])
        if parent is None:
            continue
        p = qrot(parent[1], local[b][0])
        world[b] = (tuple(parent[0][i] + p[i] for i in range(3)), qmul(parent[1], local[b][1]))
    return world


def to_unity(p):
    """legikd's default output axes for the synthetic source (Z up) -> Unity (left-handed, Y up)."""
    x, y, z = p
    return (-x, z, -y)  # Z up -> Y up right-handed: (x, z, -y); then x -> -x


def check_stream(bundles, loose):
    check(len(bundles) >= 30, f"liblo decoded {len(bundles)} bundles in 1 s")
    check(not loose, "every message arrives inside a bundle")
    paths, names, bad_types, bad_quat = set(), set(), 0, 0
    for bundle in bundles:
        for path, types, args in bundle:
            paths.add(path)
            if path in ("/VMC/Ext/Root/Pos", "/VMC/Ext/Bone/Pos"):
                bad_types += types != "sfffffff"
                if path == "/VMC/Ext/Bone/Pos":
                    names.add(args[0])
                if abs(math.sqrt(sum(a * a for a in args[4:8])) - 1.0) > 1e-5:
                    bad_quat += 1
            elif path == "/VMC/Ext/OK":
                bad_types += types != "i" or args != [1]
            elif path == "/VMC/Ext/T":
                bad_types += types != "f"
    check(paths == {"/VMC/Ext/Root/Pos", "/VMC/Ext/Bone/Pos", "/VMC/Ext/OK", "/VMC/Ext/T"},
          f"addresses are the VMC ones: {sorted(paths)}")
    check(bad_types == 0, "type tags ,sfffffff for Root/Bone, ,i 1 for OK, ,f for T")
    check(names == set(BONES), f"bone names are Unity's: {sorted(names)}")
    check(bad_quat == 0, "every quaternion is a unit quaternion (1e-5)")
    times = [args[0] for b in bundles for p, _, args in b if p == "/VMC/Ext/T"]
    check(all(b > a for a, b in zip(times, times[1:])), "/VMC/Ext/T increases")


async def ws_pause_and_last_frame(port):
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", max_size=None) as ws:
        hello = json.loads(await asyncio.wait_for(ws.recv(), 5))
        last, paused = None, False
        while last is None:  # a frame first: a pause that lands before any frame leaves none to compare
            msg = json.loads(await asyncio.wait_for(ws.recv(), 5))
            last = msg if msg["op"] == "frame" else None
        await ws.send(json.dumps({"op": "pause"}))
        end = time.monotonic() + 3
        while time.monotonic() < end:
            try:
                msg = json.loads(await asyncio.wait_for(ws.recv(), 0.3))
            except asyncio.TimeoutError:
                if paused:
                    break
                continue
            if msg["op"] == "frame":
                last = msg
            elif msg["op"] == "replay":
                paused = msg["state"] == "paused"
        return hello, paused, last


async def run(legikd, scratch):
    os.makedirs(scratch, exist_ok=True)
    lo, raw = LibloReceiver(), RawReceiver()
    lo.start()
    raw.start()
    refused = closed_port()
    cmd = [legikd, "--synthetic", "--listen", "127.0.0.1:0", "--status-interval", "0",
           "--vmc", f"127.0.0.1:{lo.server.port}", "--vmc", f"127.0.0.1:{raw.port}",
           "--vmc", f"127.0.0.1:{refused}"]
    proc, port = start(cmd, stderr=open(os.path.join(scratch, "legikd.log"), "w"))
    try:
        time.sleep(0.3)
        lo.take()
        time.sleep(1.0)
        bundles, loose = lo.take()
        check_stream(bundles, loose)
        sizes = [len(p) for p in raw.packets]
        check(len(sizes) >= 30 and max(sizes) <= 1500, f"raw datagrams <= 1500 bytes (max {max(sizes or [0])})")
        check(all(p.startswith(b"#bundle\0") for p in raw.packets), "raw datagrams are OSC bundles")

        _, _, m = http_get(port, "/metrics")
        check((metric(m, "legik_vmc_errors_total") or 0) > 0, "the refusing target's failed sends are counted")
        check((metric(m, "legik_vmc_packets_total") or 0) > 60, "VMC packets to the listening targets are counted")
        status, _, _ = http_get(port, "/health")
        check(status == 200, "legikd keeps serving with a refusing VMC target")

        hello, paused, frame = await ws_pause_and_last_frame(port)
        check(paused and frame is not None, "the replay pauses over WebSocket")
        time.sleep(0.3)
        bundles, _ = lo.take()
        check(len(bundles) >= 1, "VMC bundles arrived up to the pause")
        if frame is not None and bundles:
            world = rebuild(bundles[-1])
            joints = {c["name"]: [j["pos"] for j in c["joints"]] for c in frame["chains"]}
            pairs = [("Hips", [(a + b) / 2 for a, b in zip(joints["left"][0], joints["right"][0])])]
            for side, chain in (("Left", "left"), ("Right", "right")):
                for bone, j in zip(("UpperLeg", "LowerLeg", "Foot", "Toes"), joints[chain]):
                    pairs.append((side + bone, j))
            worst = 0.0
            for bone, joint in pairs:
                if bone not in world or joint is None:
                    check(False, f"{bone} is in the last bundle and the last frame")
                    continue
                worst = max(worst, math.dist(world[bone][0], to_unity(joint)))
            check(worst < 1e-3, f"the chain rebuilt from Hips matches the WebSocket joints (worst {worst * 1e6:.1f} µm)")
        check(proc.poll() is None, "legikd still running")
    finally:
        lo.stop = raw.stop = True
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def config_checks(legikd, scratch):
    def run_config(outputs):
        path = os.path.join(scratch, "vmc.json")
        with open(path, "w") as f:
            json.dump({"outputs": dict(outputs, listen="127.0.0.1:0")}, f)
        return subprocess.run([legikd, "--config", path, "--print-config"], capture_output=True, text=True, timeout=30)

    r = run_config({"vmc": [{"target": "127.0.0.1:39540", "bogus": 1}]})
    check(r.returncode == 2 and "/outputs/vmc/0/bogus" in r.stderr, "an unknown VMC key is refused with its path")
    r = run_config({"vmc": [{"target": "192.0.2.7:39539"}]})
    check(r.returncode == 2 and "/outputs/vmc/0/target" in r.stderr and "loopback" in r.stderr,
          "a remote VMC target needs allow_remote")
    r = run_config({"vmc": [{"target": "192.0.2.7:39539", "allow_remote": True, "bundle": False, "scale": 1.2}]})
    check(r.returncode == 0, "allow_remote opens a remote VMC target")
    r = subprocess.run([legikd, "--vmc", "localhost", "--print-config"], capture_output=True, text=True, timeout=30)
    cfg = json.loads(r.stdout) if r.returncode == 0 else {}
    check(cfg.get("outputs", {}).get("vmc", [{}])[0].get("target") == "127.0.0.1:39539",
          "--vmc HOST takes the default port 39539")
    # 50 Hz does not divide the synthetic source's 120 Hz: refused at start, before serving.
    r = subprocess.run([legikd, "--listen", "127.0.0.1:0", "--config", write_rate_config(scratch)],
                       capture_output=True, text=True, timeout=30)
    check(r.returncode == 2 and "rate_hz" in r.stderr, "a VMC rate that does not divide the source rate is refused")
    # The synthetic walk is one unnamed subject: a target naming another is refused at start.
    path = os.path.join(scratch, "subject.json")
    with open(path, "w") as f:
        json.dump({"outputs": {"vmc": [{"target": "127.0.0.1:39541", "subject": "Nobody"}]}}, f)
    r = subprocess.run([legikd, "--listen", "127.0.0.1:0", "--config", path], capture_output=True, text=True, timeout=30)
    check(r.returncode == 2 and "/outputs/vmc/0/subject" in r.stderr and "Nobody" in r.stderr,
          "a VMC target naming a subject the stream does not have is refused at start")


def write_rate_config(scratch):
    path = os.path.join(scratch, "rate.json")
    with open(path, "w") as f:
        json.dump({"outputs": {"vmc": [{"target": "127.0.0.1:39541", "rate_hz": 50}]}}, f)
    return path


def main():
    asyncio.run(run(sys.argv[1], sys.argv[2]))
    config_checks(sys.argv[1], sys.argv[2])
    finish("VMC end-to-end")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""End-to-end check of legikd as a NatNet server (outputs.natnet, --natnet-server): a NatNet 3.1
client written here from docs/natnet-protocol.md (not our C++ parser) connects over unicast,
reads SERVERINFO and MODELDEF (the marker set and the 21-bone skeleton), switches the bone
naming (motive/fbx/bvh) and the skeleton coordinates (local/global) with SetProperty, and
decodes the frames strictly (every byte walked, end-of-data 0). Unknown commands get RESPONSE 0,
ECHOREQUEST an ECHORESPONSE, KEEPALIVE nothing; garbage and truncated datagrams on the command
port are counted in /metrics and legikd keeps serving; a silent client is dropped after its
keep-alive timeout. Then our own parser (`legik natnet listen`) decodes legikd at NatNet 4.1, and
joins legikd's multicast group inside a private network namespace (skipped without unshare -n).
Last legikd as a proxy: natnet-sim -> legikd's live NatNet source -> its NatNet server, with the
valid bit cleared while it calibrates.

usage: e2e_natnet_server.py LEGIKD LEGIK SCRATCH_DIR
Loopback only, ephemeral ports; every wait is bounded; legikd is killed on any failure.
"""
import json
import math
import os
import socket
import struct
import subprocess
import sys
import time

from legikd_harness import check, finish, http_get, metric, start

NAT_CONNECT, NAT_SERVERINFO, NAT_REQUEST, NAT_RESPONSE = 0, 1, 2, 3
NAT_REQUEST_MODELDEF, NAT_MODELDEF, NAT_FRAMEOFDATA = 4, 5, 7
NAT_KEEPALIVE, NAT_ECHOREQUEST, NAT_ECHORESPONSE = 10, 12, 13

NAMES = {  # bone id -> (Motive, FBX, BVH), the Unity plugin's tables
    1: ("Hip", "Hips", "Hips"), 14: ("LThigh", "LeftUpLeg", "LeftHip"),
    15: ("LShin", "LeftLeg", "LeftKnee"), 16: ("LFoot", "LeftFoot", "LeftAnkle"),
    20: ("LToe", "LeftToeBase", "LeftToe"), 2: ("Ab", "Spine", "Chest"), 3: ("Chest", "Spine1", "Chest2"),
}


class Cursor:
    def __init__(self, data):
        self.data, self.pos = data, 0

    def take(self, fmt):
        size = struct.calcsize("<" + fmt)
        if self.pos + size > len(self.data):
            raise ValueError(f"truncated at {self.pos}")
        values = struct.unpack_from("<" + fmt, self.data, self.pos)
        self.pos += size
        return values if len(values) > 1 else values[0]

    def cstr(self):
        end = self.data.index(b"\0", self.pos)
        s = self.data[self.pos:end].decode()
        self.pos = end + 1
        return s


def packet(message_id, payload=b""):
    return struct.pack("<HH", message_id, len(payload)) + payload


def model_def_31(payload):
    """NAT_MODELDEF at 3.1: marker sets and skeletons (other types fail the test)."""
    c = Cursor(payload)
    sets, skeletons = {}, []
    for _ in range(c.take("i")):
        kind = c.take("i")
        if kind == 0:
            name = c.cstr()
            sets[name] = [c.cstr() for _ in range(c.take("i"))]
        elif kind == 2:
            sk = {"name": c.cstr(), "id": c.take("i"), "bones": []}
            for _ in range(c.take("i")):
                bone = {"name": c.cstr(), "id": c.take("i"), "parent": c.take("i"), "offset": c.take("fff")}
                n = c.take("i")  # 3.0+: marker offsets and active labels
                c.take("f" * 3 * n + "i" * n) if n else None
                sk["bones"].append(bone)
            skeletons.append(sk)
        else:
            raise ValueError(f"unexpected description type {kind}")
    if c.pos != len(payload):
        raise ValueError(f"{len(payload) - c.pos} bytes after the descriptions")
    return sets, skeletons


def rigid_body_31(c):
    rb_id, x, y, z, qx, qy, qz, qw, err, params = c.take("iffffffffh")
    return {"id": rb_id, "pos": (x, y, z), "quat": (qx, qy, qz, qw), "params": params}


def frame_31(payload):
    """NAT_FRAMEOFDATA at 3.1, walked to the last byte."""
    c = Cursor(payload)
    f = {"number": c.take("i"), "sets": {}, "skeletons": [], "labeled": []}
    for _ in range(c.take("i")):
        name = c.cstr()
        f["sets"][name] = [c.take("fff") for _ in range(c.take("i"))]
    for _ in range(c.take("i")):
        c.take("fff")
    rigid_bodies = c.take("i")
    for _ in range(rigid_bodies):
        rigid_body_31(c)
    for _ in range(c.take("i")):
        sk_id = c.take("i")
        f["skeletons"].append({"id": sk_id, "bones": [rigid_body_31(c) for _ in range(c.take("i"))]})
    for _ in range(c.take("i")):
        m_id, x, y, z, size, params, residual = c.take("iffffhf")
        f["labeled"].append((m_id, (x, y, z)))
    for _ in range(2):  # force plates, devices
        for _ in range(c.take("i")):
            c.take("i")
            for _ in range(c.take("i")):
                c.take("f" * c.take("i"))
    f["timecode"] = c.take("II")
    f["timestamp"] = c.take("d")
    f["stamps"] = c.take("QQQ")
    f["params"] = c.take("h")
    eod = c.take("i")
    if eod != 0 or c.pos != len(payload):
        raise ValueError(f"eod {eod}, {len(payload) - c.pos} bytes left")
    f["rigid_bodies"] = rigid_bodies
    return f


class Client:
    """A unicast NatNet client: frames and replies arrive at its one socket (as the SDK samples')."""

    def __init__(self, port):
        self.server = ("127.0.0.1", port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.sock.bind(("127.0.0.1", 0))
        self.frames = []
        self.last_keepalive = time.time()

    def send(self, message_id, payload=b""):
        self.sock.sendto(packet(message_id, payload), self.server)

    def recv(self, want, seconds=2.0):
        """The next message `want` (frames on the way are kept); None on timeout."""
        deadline = time.time() + seconds
        while time.time() < deadline:
            if time.time() - self.last_keepalive > 0.5:
                self.send(NAT_KEEPALIVE)
                self.last_keepalive = time.time()
            self.sock.settimeout(max(0.01, min(0.2, deadline - time.time())))
            try:
                data = self.sock.recv(65536)
            except socket.timeout:
                continue
            message_id, length = struct.unpack_from("<HH", data)
            if len(data) != 4 + length:
                raise ValueError(f"message {message_id}: datagram {len(data)} bytes, header says {4 + length}")
            if message_id == NAT_FRAMEOFDATA and want != NAT_FRAMEOFDATA:
                self.frames.append(data[4:])
                continue
            if message_id == want:
                return data[4:]
            raise ValueError(f"unexpected message {message_id} while waiting for {want}")
        return None

    def request(self, command):
        self.send(NAT_REQUEST, command.encode() + b"\0")
        return self.recv(NAT_RESPONSE)

    def frame(self, seconds=2.0):
        payload = self.recv(NAT_FRAMEOFDATA, seconds)
        return frame_31(payload) if payload is not None else None


def free_port_pair():
    """A command port whose next port is free too (both UDP on 127.0.0.1)."""
    for _ in range(50):
        a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        a.bind(("127.0.0.1", 0))
        port = a.getsockname()[1]
        b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            b.bind(("127.0.0.1", port + 1))
        except OSError:
            a.close()
            continue
        a.close()
        b.close()
        return port
    raise SystemExit("no free port pair")


def bone_names(skeleton):
    return {b["id"]: b["name"] for b in skeleton["bones"]}


def check_model(client, naming):
    client.send(NAT_REQUEST_MODELDEF)
    payload = client.recv(NAT_MODELDEF)
    if not check(payload is not None, f"MODELDEF answered ({naming})"):
        return None
    sets, skeletons = model_def_31(payload)
    check(len(skeletons) == 1 and len(skeletons[0]["bones"]) == 21, f"one skeleton of 21 bones ({naming})")
    sk = skeletons[0]
    names = bone_names(sk)
    column = {"motive": 0, "fbx": 1, "bvh": 2}[naming]
    wrong = [(i, names.get(i)) for i, n in NAMES.items() if names.get(i) != "legik_" + n[column]]
    check(not wrong, f"bone names follow the {naming} convention (wrong: {wrong})")
    return sets, sk


def unit(q):
    return abs(math.sqrt(sum(v * v for v in q)) - 1.0) < 1e-4


def main():
    legikd, legik, scratch = sys.argv[1], sys.argv[2], sys.argv[3]
    os.makedirs(scratch, exist_ok=True)
    port = free_port_pair()
    config = os.path.join(scratch, "natnet_server.json")
    with open(config, "w") as f:
        json.dump({"outputs": {"natnet": {"client_timeout_s": 1.5}}}, f)
    proc, http = start([legikd, "--config", config, "--listen", "127.0.0.1:0", "--status-interval", "0",
                        "--natnet-server", f"127.0.0.1:{port}"])
    try:
        run_checks(proc, http, port)
        check_start_errors(legikd, port)
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
    check(proc.returncode == 0, f"legikd exits 0 on SIGTERM (got {proc.returncode})")
    check_our_parser(legikd, legik, scratch)
    check_multicast(legikd, legik, scratch)
    check_proxy(legikd, legik, scratch)
    finish("NatNet server")


def run_checks(proc, http, port):
    client = Client(port)
    client.send(NAT_CONNECT, b"NatNetLib".ljust(256, b"\0") + bytes([3, 1, 0, 0, 3, 1, 0, 0]))
    info = client.recv(NAT_SERVERINFO)
    if not check(info is not None and len(info) == 279, "CONNECT answered with a 279-byte SERVERINFO"):
        return
    c = Cursor(info)
    name = info[:256].split(b"\0")[0].decode()
    c.pos = 256
    app, natnet = c.take("BBBB"), c.take("BBBB")
    clock, data_port, multicast = c.take("QHB")
    check(name == "legikd" and natnet[:2] == (3, 1), f"SERVERINFO: {name}, NatNet {natnet}")
    check(data_port == port + 1 and multicast == 0 and clock == 10**9,
          f"SERVERINFO: data port {data_port} (= command + 1), unicast, clock {clock} Hz")

    sets, sk = check_model(client, "motive") or ({}, None)
    if sk is None:
        return
    check(len(sets) == 1 and len(next(iter(sets.values()))) >= 10, f"one marker set with the source's labels: "
          f"{[(k, len(v)) for k, v in sets.items()]}")
    parents = {b["id"]: b["parent"] for b in sk["bones"]}
    check(parents[1] == 0 and parents[14] == 1 and parents[15] == 14 and parents[20] == 16 and parents[5] == 4,
          "parents: Hip root, LThigh under Hip, LShin under LThigh, LToe under LFoot, Head under Neck")
    check(all(parents[b["id"]] < b["id"] for b in sk["bones"]), "parents come before their children")
    hip_offset = sk["bones"][0]["offset"]
    check(0.5 < hip_offset[1] < 1.5, f"the Hip's rest offset is its height (y up): {hip_offset}")

    # Frames: unicast to the CONNECT's address, the skeleton in local coordinates.
    frames = [client.frame() for _ in range(20)]
    frames = [f for f in frames if f is not None]
    if not check(len(frames) == 20, f"20 frames decoded strictly at 3.1 ({len(frames)})"):
        return
    f = frames[-1]
    bones = {b["id"] & 0xFFFF: b for b in f["skeletons"][0]["bones"]} if f["skeletons"] else {}
    check(len(f["skeletons"]) == 1 and len(bones) == 21 and f["skeletons"][0]["id"] == sk["id"],
          "each frame carries the skeleton with 21 bones")
    check(all(b["id"] == (sk["id"] << 16 | k) for k, b in bones.items()) and sorted(bones) == list(range(1, 22)),
          "bone ids are skeleton_id << 16 | bone_id")
    check(all(unit(b["quat"]) for b in bones.values()), "every bone quaternion is a unit quaternion")
    check(f["labeled"] and all(m[0] >> 16 == 1 for m in f["labeled"]),
          f"{len(f['labeled'])} labeled markers passed through")
    numbers = [fr["number"] for fr in frames]
    check(all(b > a for a, b in zip(numbers, numbers[1:])), "frame numbers increase")
    tracked = [k for k, b in bones.items() if b["params"] & 1]
    check({1, 14, 15, 16, 17, 18, 19}.issubset(tracked), f"legs tracked (valid bit) in a solved frame: {tracked}")
    shin = bones[15]["pos"]
    check(abs(shin[0]) < 1e-3 and abs(shin[2]) < 1e-3 and -0.6 < shin[1] < -0.3,
          f"local: LShin sits at its rest offset under LThigh: {shin}")
    hip_y = bones[1]["pos"][1]
    check(0.5 < hip_y < 1.3, f"Motive axes (Y up, from the Z-up source): Hip height {hip_y:.3f} m")
    labeled_y = [m[1][1] for m in f["labeled"]]
    check(min(labeled_y) > -0.05 and max(labeled_y) < 2.0, "labeled markers are Y up too")

    # Commands.
    r = client.request("SetProperty,,Bone Naming Convention,1")
    check(r == struct.pack("<i", 0), "SetProperty naming -> RESPONSE int32 0")
    changed = False
    for _ in range(20):
        fr = client.frame()
        if fr and fr["params"] & 0x02:
            changed = True
            break
    check(changed, "frames after a naming change carry 'tracked models changed' (0x02)")
    check_model(client, "fbx")
    check(client.request("SetProperty,,Bone Naming Convention,2") == struct.pack("<i", 0), "naming 2 -> RESPONSE 0")
    check_model(client, "bvh")
    check(client.request("SetProperty,,Skeleton Coordinates,false") == struct.pack("<i", 0),
          "SetProperty coordinates false -> RESPONSE 0")
    client.frames.clear()
    g = client.frame()
    gb = {b["id"] & 0xFFFF: b for b in g["skeletons"][0]["bones"]} if g else {}
    check(g is not None and gb[14]["pos"][1] > 0.4 and gb[15]["pos"][1] < gb[14]["pos"][1],
          f"global: LThigh at hip height, LShin below it: {gb.get(14, {}).get('pos')}, {gb.get(15, {}).get('pos')}")
    check(g is not None and abs(gb[14]["pos"][1] - gb[1]["pos"][1]) < 0.2, "global: LThigh near the Hip")
    check(client.request("SetProperty,,Skeleton Coordinates,true") == struct.pack("<i", 0), "coordinates true -> 0")
    client.frames.clear()
    l = client.frame()
    lb = {b["id"] & 0xFFFF: b for b in l["skeletons"][0]["bones"]} if l else {}
    check(l is not None and abs(lb[14]["pos"][1]) < 0.2, f"local again: LThigh at its offset {lb.get(14, {}).get('pos')}")
    check(client.request("NoSuchCommand,1,2") == struct.pack("<i", 0), "an unknown command -> RESPONSE int32 0")
    client.send(NAT_ECHOREQUEST, struct.pack("<Q", 0x1122334455667788))
    echo = client.recv(NAT_ECHORESPONSE)
    check(echo is not None and len(echo) == 16 and struct.unpack("<QQ", echo)[0] == 0x1122334455667788,
          "ECHOREQUEST -> ECHORESPONSE with the client's stamp")
    client.send(NAT_KEEPALIVE)
    try:
        client.recv(NAT_FRAMEOFDATA, 0.3)  # anything but a frame raises
        check(True, "KEEPALIVE gets no reply")
    except ValueError as e:
        check(False, f"KEEPALIVE gets no reply ({e})")

    # Garbage and truncated datagrams: counted, unanswered, legikd keeps serving.
    _, _, before = http_get(http, "/metrics")
    bad0 = metric(before, "legik_natnet_server_bad_requests_total")
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    raw.bind(("127.0.0.1", 0))
    raw.settimeout(0.3)
    garbage = [b"", b"\x07", b"\x00\x00\x05", struct.pack("<HH", 0xFFFF, 4) + b"abcd",
               struct.pack("<HH", NAT_REQUEST, 1000) + b"Set",  # truncated
               struct.pack("<HH", NAT_MODELDEF, 0),               # server-to-client message
               bytes(range(256)) * 4]
    for _ in range(10):
        for g in garbage:
            raw.sendto(g, client.server)
        time.sleep(0.01)
    try:
        reply = raw.recv(65536)
        check(False, f"garbage is not answered (got {reply[:8]!r})")
    except socket.timeout:
        check(True, "garbage is not answered")
    time.sleep(0.2)
    _, _, after = http_get(http, "/metrics")
    bad = metric(after, "legik_natnet_server_bad_requests_total") - bad0
    check(bad == 10 * len(garbage), f"{bad:.0f} of {10 * len(garbage)} bad datagrams counted")
    check(proc.poll() is None and client.frame() is not None, "legikd alive and streaming after the garbage")
    check(metric(after, "legik_natnet_server_packets_total") > 20, "legik_natnet_server_packets_total counts")

    # A client that connects and goes silent is dropped after client_timeout_s (1.5 s).
    silent = Client(port)
    silent.send(NAT_CONNECT)
    check(silent.recv(NAT_SERVERINFO) is not None, "a second client connects (0-byte CONNECT)")
    _, _, m = http_get(http, "/metrics")
    check(metric(m, "legik_natnet_server_clients") == 2, "legik_natnet_server_clients = 2")
    deadline = time.time() + 3.0
    while time.time() < deadline:
        client.frame(0.3)  # keeps the first client alive (KEEPALIVE every 0.5 s)
    _, _, m = http_get(http, "/metrics")
    check(metric(m, "legik_natnet_server_clients") == 1 and
          metric(m, "legik_natnet_server_clients_timed_out_total") == 1,
          "the silent client is dropped after its keep-alive timeout, the live one is kept")
    check(client.frame() is not None, "the live client still gets frames")


def check_start_errors(legikd, port):
    """A non-loopback address without the allow flag, and a port already taken, stop legikd at
    start with exit 2 and a message naming them (nothing is bound off loopback: --print-config
    checks the config only)."""
    r = subprocess.run([legikd, "--natnet-server", "192.0.2.1", "--print-config"], capture_output=True, timeout=30)
    check(r.returncode == 2 and b"/outputs/natnet/local" in r.stderr and b"--natnet-allow-remote" in r.stderr,
          f"--natnet-server off loopback needs --natnet-allow-remote (exit {r.returncode})")
    r = subprocess.run([legikd, "--listen", "127.0.0.1:0", "--status-interval", "0",
                        "--natnet-server", f"127.0.0.1:{port}"], capture_output=True, timeout=60)
    check(r.returncode == 2 and f"127.0.0.1:{port}".encode() in r.stderr,
          f"a command port in use stops a second legikd with exit 2 naming it ({r.stderr.decode().strip()})")


def check_our_parser(legikd, legik, scratch):
    """legik natnet listen (our NatNetClient and parser) against legikd serving NatNet 4.1."""
    port = free_port_pair()
    config = os.path.join(scratch, "natnet_server_41.json")
    with open(config, "w") as f:
        json.dump({"outputs": {"natnet": {"command_port": port, "data_port": port + 1, "natnet_version": "4.1",
                                          "naming": "fbx", "coordinates": "global"}}}, f)
    proc, _ = start([legikd, "--config", config, "--listen", "127.0.0.1:0", "--status-interval", "0"])
    try:
        out = subprocess.run([legik, "natnet", "listen", "--server", "127.0.0.1", "--command-port", str(port),
                              "--count", "5", "--json", "--timeout", "10"], capture_output=True, timeout=30)
    finally:
        proc.terminate()
        proc.wait(10)
    lines = [json.loads(l) for l in out.stdout.decode().splitlines() if l.strip()]
    check(out.returncode == 0 and len(lines) == 5, f"legik natnet listen decodes 5 frames from legikd at 4.1 "
          f"(exit {out.returncode}; {out.stderr.decode().strip()})")
    check("NatNet 4.1" in out.stderr.decode(), "our client learnt NatNet 4.1 from legikd's SERVERINFO")
    sk = lines[-1].get("skeletons", []) if lines else []
    check(len(sk) == 1 and len(sk[0].get("bones", [])) == 21, "our parser sees the skeleton's 21 bones at 4.1")


def check_multicast(legikd, legik, scratch):
    """Multicast inside a private network namespace of its own (lo only, the group routed to lo,
    natnet-protocol.md §10): legikd sends to the group, `legik natnet listen` joins it."""
    if subprocess.run(["unshare", "-n", "true"], capture_output=True).returncode != 0:
        print("skip: multicast (cannot create a network namespace here: needs unshare -n)", flush=True)
        return
    config = os.path.join(scratch, "natnet_server_multicast.json")
    with open(config, "w") as f:
        json.dump({"outputs": {"natnet": {"multicast_group": "239.255.42.100"}}}, f)
    out = os.path.join(scratch, "multicast.jsonl")
    script = (
        "ip link set lo up && ip link set lo multicast on && ip route add 239.0.0.0/8 dev lo || exit 9; "
        f"timeout 30 {legikd} --config {config} --listen 127.0.0.1:0 --status-interval 0 >/dev/null 2>&1 & L=$!; "
        f"timeout 20 {legik} natnet listen --command-port 1510 --multicast 239.255.42.100 --data-port 1511 "
        f"--count 5 --json --timeout 10 > {out}; R=$?; kill $L; wait $L; exit $R")
    r = subprocess.run(["timeout", "40", "unshare", "-n", "sh", "-c", script], capture_output=True, timeout=60)
    lines = []
    if os.path.exists(out):
        lines = [json.loads(l) for l in open(out) if l.strip()]
    check(r.returncode == 0 and len(lines) == 5, f"multicast: legik natnet listen joins 239.255.42.100 and decodes "
          f"5 frames from legikd (exit {r.returncode})")
    check(bool(lines) and len(lines[-1]["skeletons"][0]["bones"]) == 21, "multicast frames carry the 21 bones")


def check_proxy(legikd, legik, scratch):
    """Motive -> legikd -> a NatNet client: `legik natnet-sim` (Y up) feeds legikd's live NatNet
    source; while legikd calibrates (1 s) the skeleton's bones go out with the tracking-valid bit
    cleared, then tracked, and the learnt rest pose flags "tracked models changed"."""
    ready = os.path.join(scratch, "proxy-sim.ready")
    if os.path.exists(ready):
        os.remove(ready)
    sim = subprocess.Popen([legik, "natnet-sim", "synthetic", "--unicast", "--local", "127.0.0.1",
                            "--command-port", "0", "--data-port", "0", "--rate", "100", "--up-axis", "y",
                            "--loop", "--ready-file", ready], stderr=subprocess.DEVNULL)
    legik_proc = None
    try:
        deadline = time.time() + 20
        while time.time() < deadline and not (os.path.exists(ready) and len(open(ready).read().split()) == 2):
            time.sleep(0.05)
        sim_port = int(open(ready).read().split()[0])
        port = free_port_pair()
        config = os.path.join(scratch, "natnet_proxy.json")
        with open(config, "w") as f:
            json.dump({"source": {"kind": "natnet", "natnet": {"server": f"127.0.0.1:{sim_port}", "unicast": True,
                                                              "local": "127.0.0.1", "up": "y"}},
                       "calibration": {"seconds": 1.0}}, f)
        legik_proc, _ = start([legikd, "--config", config, "--listen", "127.0.0.1:0", "--status-interval", "0",
                               "--natnet-server", f"127.0.0.1:{port}"], stderr=subprocess.DEVNULL)
        client = Client(port)
        client.send(NAT_CONNECT)
        check(client.recv(NAT_SERVERINFO) is not None, "proxy: a client connects to legikd fed by natnet-sim")
        untracked = tracked = changed = 0
        deadline = time.time() + 15
        while time.time() < deadline and tracked < 20:
            f = client.frame(1.0)
            if not f or not f["skeletons"]:
                continue
            valid = [b["params"] & 1 for b in f["skeletons"][0]["bones"]]
            if not any(valid):
                untracked += 1
            elif all(valid[i] for i in (0, 13, 14, 15, 16, 17, 18)):
                tracked += 1
                changed += 1 if f["params"] & 0x02 else 0
        check(untracked > 0, f"proxy: while legikd calibrates every bone has the valid bit cleared ({untracked} frames)")
        check(tracked >= 20, f"proxy: after calibration the legs are tracked ({tracked} frames)")
        check(changed > 0, "proxy: the learnt rest pose sets 'tracked models changed'")
        client.send(NAT_REQUEST_MODELDEF)
        payload = client.recv(NAT_MODELDEF)
        sets, skeletons = model_def_31(payload) if payload else ({}, [])
        check(len(skeletons) == 1 and sets and len(next(iter(sets.values()))) >= 10,
              "proxy: MODELDEF passes the source's marker set through with the skeleton")
    finally:
        for p in (legik_proc, sim):
            if p is not None:
                p.terminate()
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""legikd's live NatNet source end to end on loopback unicast: `legik natnet-sim` -> legikd
--natnet -> Debian's python3-websockets.

usage: e2e_natnet.py LEGIK LEGIKD SCRATCH_DIR MODE
MODE
  stream   hello names the NatNet source, frames are "calibrating" first and solved after the
           live calibration window, /metrics and /health follow the source, SIGTERM exits 0.
  garbage  100,000 malformed, truncated and garbage datagrams on legikd's NatNet sockets while
           the emulator streams: no crash, good frames still solved and published, every bad
           datagram counted in legik_natnet_malformed_total (or, when the kernel dropped it
           because the socket buffer was full, in legik_natnet_kernel_drops_total).
  restart  the emulator stops and comes back with other frame numbers and another NatNet
           version (twice): legikd reconnects, re-requests model definitions and publishes
           solved frames again within 2 s of the new emulator's start (the times are printed).
Every wait is bounded; legikd and the emulators are killed on any failure. Ports are ephemeral.
"""
import asyncio
import json
import os
import random
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import urllib.request

import websockets

from legikd_harness import check, enter_network_namespace, finish

PROCS = []


def wait_for(pred, timeout, step=0.02):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = pred()
        if value:
            return value
        time.sleep(step)
    return pred()


def start_sim(legik, scratch, tag, version, first_frame, command_port=0, multicast=None):
    ready = os.path.join(scratch, f"sim-{tag}.ready")
    if os.path.exists(ready):
        os.remove(ready)
    delivery = ["--multicast", multicast[0]] if multicast else ["--unicast"]
    args = [legik, "natnet-sim", "synthetic", *delivery, "--local", "127.0.0.1",
            "--command-port", str(command_port), "--data-port", str(multicast[1] if multicast else 0), "--rate", "100",
            "--natnet-version", version, "--up-axis", "y", "--loop",
            "--first-frame", str(first_frame), "--ready-file", ready]
    proc = subprocess.Popen(args, stderr=open(os.path.join(scratch, f"sim-{tag}.log"), "w"))
    PROCS.append(proc)

    def ports():
        if not os.path.exists(ready):
            return None
        text = open(ready).read().split()
        return (int(text[0]), int(text[1])) if len(text) == 2 else None

    got = wait_for(ports, 20)
    if not got:
        raise SystemExit(f"natnet-sim {tag} wrote no ready file within 20 s")
    return proc, got[0], time.monotonic()


def start_legikd(legikd, scratch, command_port, calibration_s, multicast=None):
    config = os.path.join(scratch, "legikd.json")
    natnet = {"server": f"127.0.0.1:{command_port}", "unicast": multicast is None, "local": "127.0.0.1", "up": "y"}
    if multicast:
        natnet.update({"multicast_group": multicast[0], "data_port": multicast[1]})
    with open(config, "w") as f:
        json.dump({"source": {"kind": "natnet", "natnet": natnet},
                   "calibration": {"seconds": calibration_s},
                   "outputs": {"listen": "127.0.0.1:0"},
                   "logging": {"level": "info", "status_interval_s": 1}}, f)
    log_path = os.path.join(scratch, "legikd.log")
    proc = subprocess.Popen([legikd, "--config", config], stdout=subprocess.PIPE,
                            stderr=open(log_path, "w"))
    PROCS.append(proc)
    line = []
    reader = threading.Thread(target=lambda: line.append(proc.stdout.readline().decode()))
    reader.start()
    reader.join(30)
    if not line or not line[0].startswith("legikd listening on "):
        raise SystemExit(f"legikd printed no listen line within 30 s: {line!r}; "
                         f"log: {open(log_path).read()[-2000:]}")
    http_port = int(line[0].split()[-1].rsplit(":", 1)[1])
    log = open(log_path).read()
    m = re.search(r"natnet: command socket port (\d+), data socket port (\d+)", log)
    if not m:
        raise SystemExit("legikd logged no NatNet socket ports")
    return proc, http_port, int(m.group(1)), int(m.group(2))


def http_get(port, path):
    with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=5) as r:
        return r.read().decode()


def metric(port, name):
    for line in http_get(port, "/metrics").splitlines():
        if line.startswith(name + " "):
            return float(line.split()[1])
    return None


def solved(frame):
    return frame["op"] == "frame" and all(c["status"] in ("converged", "degraded")
                                          for c in frame["chains"])


class StreamReader:
    """A WebSocket client on its own thread: keeps hello and every frame with its receive time."""

    def __init__(self, port):
        self.port = port
        self.hello = None
        self.frames = []  # (monotonic time, frame)
        self.error = None
        self.stop = threading.Event()
        self.thread = threading.Thread(target=lambda: asyncio.run(self.run()), daemon=True)
        self.thread.start()

    async def run(self):
        try:
            async with websockets.connect(f"ws://127.0.0.1:{self.port}/stream",
                                          subprotocols=["legik.v1"], max_size=1 << 20) as ws:
                self.hello = json.loads(await asyncio.wait_for(ws.recv(), 5))
                while not self.stop.is_set():
                    try:
                        msg = json.loads(await asyncio.wait_for(ws.recv(), 0.2))
                    except asyncio.TimeoutError:
                        continue
                    if msg.get("op") == "frame":
                        self.frames.append((time.monotonic(), msg))
        except Exception as e:  # reported by the caller
            self.error = repr(e)

    def close(self):
        self.stop.set()
        self.thread.join(5)

    def first_solved_after(self, t0, pred=lambda f: True):
        for t, f in list(self.frames):
            if t >= t0 and solved(f) and pred(f):
                return t, f
        return None


def stop_legikd(proc):
    proc.send_signal(signal.SIGTERM)
    try:
        rc = proc.wait(5)
    except subprocess.TimeoutExpired:
        proc.kill()
        rc = None
    check(rc == 0, f"legikd exits 0 on SIGTERM (rc {rc})")


def run_stream(legik, legikd, scratch):
    sim, command_port, _ = start_sim(legik, scratch, "a", "3.0", 1000)
    proc, port, _, _ = start_legikd(legikd, scratch, command_port, 3.0)
    reader = StreamReader(port)
    wait_for(lambda: reader.hello is not None or reader.error, 5)
    hello = reader.hello or {}
    check(hello.get("op") == "hello", f"hello received ({reader.error})")
    source = hello.get("source", {})
    check(source.get("kind") == "natnet", "hello source kind natnet")
    check("Motive" in source.get("name", "") and "NatNet 3.0" in source.get("name", ""),
          f"hello source name names the server ({source.get('name')})")
    check(abs(source.get("rate_hz", 0) - 100.0) < 1.0, f"source rate 100 Hz ({source.get('rate_hz')})")
    check(hello.get("up") == "+y", "up +y (the NatNet stream's axis)")
    check([c["name"] for c in hello.get("chains", [])] == ["left", "right"], "two chains")
    got = wait_for(lambda: reader.first_solved_after(0), 10)
    check(got is not None, "solved frames after the live calibration")
    calibrating = [f for _, f in reader.frames if f["chains"][0]["status"] == "calibrating"]
    check(len(calibrating) > 50, f"frames published as calibrating first ({len(calibrating)})")
    for f in calibrating[:20]:
        check(f["status"] == "invalid" and all(j["pos"] is None for j in f["chains"][0]["joints"]),
              "a calibrating frame has status invalid and no positions")
        # Joints that are markers are named by the stream's label; model joints ("left.hip") are
        # not measured.
        markers = [j for j in f["chains"][0]["joints"] if "." not in j["name"]]
        check(markers and all(j["measured"] is not None for j in markers),
              "a calibrating frame carries the measured markers")
    # The calibration progress the dashboard shows: frames collected of the window's need.
    progress = [f["chains"][0].get("calibration") for f in calibrating]
    if check(all(p and p["needed"] > 0 for p in progress), "calibrating frames say frames collected of needed"):
        collected = [p["frames"] for p in progress]
        check(all(b >= a for a, b in zip(collected, collected[1:])) and collected[-1] > collected[0]
              and collected[-1] <= progress[-1]["needed"],
              f"the collected count grows towards the need ({collected[0]} .. {collected[-1]} of "
              f"{progress[-1]['needed']})")
    check(all("calibration" not in c for _, f in reader.frames if solved(f) for c in f["chains"]),
          "solved frames carry no calibration progress")
    model = hello.get("chains", [{}])[0].get("model")
    print(f"model with no flags: {model}")
    if got:
        print(f"first solved frame {len(calibrating)} frames after connecting "
              f"({len(calibrating) / 100.0:.2f} s at 100 Hz; window 3 s of visible frames)")
    metrics_a = metric(port, "legik_frames_in_total")
    time.sleep(1.0)
    metrics_b = metric(port, "legik_frames_in_total")
    check(metrics_b is not None and metrics_b - metrics_a > 50, f"frames_in moves ({metrics_a} -> {metrics_b})")
    check(metric(port, "legik_natnet_handshakes_total") >= 1, "handshake counted")
    check(metric(port, "legik_natnet_model_defs_total") >= 1, "model definitions counted")
    check(metric(port, "legik_natnet_malformed_total") == 0, "no malformed NatNet datagrams")
    health = json.loads(http_get(port, "/health"))
    check(health["source"]["kind"] == "natnet" and health["source"]["state"] == "running",
          f"/health source natnet running ({health['source']})")
    reader.close()
    after = [f for _, f in reader.frames if solved(f)]
    check(len(after) > 50, f"solved frames keep coming ({len(after)})")
    numbers = [f["source_frame"] for f in after]
    check(all(b > a for a, b in zip(numbers, numbers[1:])), "source_frame increases")
    check(all(n >= 1000 for n in numbers), "source_frame is the NatNet frame number")
    errs = [j["err_m"] for f in after for c in f["chains"] for j in c["joints"]
            if j.get("err_m") is not None]
    errs.sort()
    if check(errs, "joints carry err_m"):
        median = errs[len(errs) // 2]
        print(f"err_m over {len(errs)} joints: median {median * 1000:.1f} mm, max {errs[-1] * 1000:.1f} mm")
        check(median < 0.05, f"median joint error below 5 cm ({median:.4f} m)")
    stop_legikd(proc)
    sim.terminate()


def real_frame(command_port):
    """One NAT_FRAMEOFDATA from the emulator, as a client that connects and disconnects."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(2)
    s.sendto(struct.pack("<HH", 0, 0), ("127.0.0.1", command_port))
    frame = None
    end = time.monotonic() + 5
    while frame is None and time.monotonic() < end:
        data, _ = s.recvfrom(65536)
        if struct.unpack_from("<H", data)[0] == 7:
            frame = data
    s.sendto(struct.pack("<HH", 9, 0), ("127.0.0.1", command_port))
    s.close()
    if frame is None:
        raise SystemExit("the emulator sent no frame to a test client")
    return frame


KNOWN_IDS = set(range(15)) | {100}


def bad_datagrams(frame, count, seed):
    """Garbage, truncated and malformed datagrams, none of which parses as a NatNet message."""
    rng = random.Random(seed)
    out = []
    for i in range(count):
        kind = i % 4
        if kind == 0:  # garbage: random bytes whose id is no NatNet message
            d = bytearray(rng.randbytes(rng.randrange(0, 600)))
            if len(d) >= 2 and struct.unpack_from("<H", d)[0] in KNOWN_IDS:
                d[1] = 0xFF
        elif kind == 1:  # truncated: the header still claims the whole frame
            d = frame[:rng.randrange(0, len(frame))]
        elif kind == 2:  # truncated with a consistent header: the frame body ends early
            k = rng.randrange(4, len(frame))
            d = struct.pack("<HH", 7, k - 4) + frame[4:k]
        else:  # malformed: an impossible marker-set count
            d = bytearray(frame)
            struct.pack_into("<i", d, 8, rng.choice([0x7FFFFFFF, -1, 100000]))
        out.append(bytes(d))
    return out


def run_garbage(legik, legikd, scratch):
    sim, command_port, _ = start_sim(legik, scratch, "a", "3.0", 1)
    proc, port, legikd_cmd, legikd_data = start_legikd(legikd, scratch, command_port, 1.0)
    reader = StreamReader(port)
    check(wait_for(lambda: reader.first_solved_after(0), 10) is not None, "solved before the flood")
    datagrams = bad_datagrams(real_frame(command_port), 100_000, seed=8)
    base = metric(port, "legik_natnet_malformed_total")
    base_drops = metric(port, "legik_natnet_kernel_drops_total")
    published_before = metric(port, "legik_frames_published_total")
    out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    targets = [("127.0.0.1", legikd_cmd), ("127.0.0.1", legikd_data)]

    def accounted():
        """Bad datagrams legikd counted, and datagrams the kernel dropped before legikd read them."""
        return (metric(port, "legik_natnet_malformed_total") - base,
                metric(port, "legik_natnet_kernel_drops_total") - base_drops)

    t0 = time.monotonic()
    batch = 1000
    stalled = False
    for start in range(0, len(datagrams), batch):
        for k in range(start, min(start + batch, len(datagrams))):
            out.sendto(datagrams[k], targets[k % 2])
        sent = min(start + batch, len(datagrams))
        # Flow control: let legikd read this batch before the next. A datagram beyond the socket
        # buffer is dropped by the kernel (a loaded machine, a sanitizer build); legikd reports
        # those in legik_natnet_kernel_drops_total, so every datagram sent is accounted for.
        if not wait_for(lambda: sum(accounted()) >= sent, 10, 0.01):
            stalled = True
            break
    flood_s = time.monotonic() - t0
    t1 = time.monotonic()
    time.sleep(0.3)  # the kernel-drop figure is sampled every 100 ms
    counted, dropped = accounted()
    print(f"bad datagrams: sent {len(datagrams)}, counted {int(counted)} in "
          f"legik_natnet_malformed_total, {int(dropped)} dropped by the kernel "
          f"(legik_natnet_kernel_drops_total), flood {flood_s:.2f} s")
    check(not stalled, "legikd kept reading during the flood")
    check(counted <= len(datagrams), f"no datagram counted twice ({int(counted)} of {len(datagrams)})")
    # The kernel's drops may include good frames of the emulator's stream as well, so the sum is
    # at least the number sent, never less: no bad datagram went unaccounted.
    check(counted + dropped >= len(datagrams),
          f"every bad datagram counted or reported dropped ({int(counted)} + {int(dropped)} "
          f"of {len(datagrams)})")
    check(counted >= 0.2 * len(datagrams), f"bad datagrams reached legikd and were parsed ({int(counted)})")
    check(proc.poll() is None, "legikd still running after the flood")
    time.sleep(0.5)
    during = [f for t, f in reader.frames if t0 <= t <= t1]
    good = [f for f in during if solved(f)]
    print(f"frames published during the flood: {len(during)}, solved {len(good)} "
          f"(legik_frames_published_total {published_before} -> {metric(port, 'legik_frames_published_total')})")
    check(len(good) >= 0.5 * 100 * flood_s, f"good frames still solved during the flood ({len(good)})")
    check(reader.first_solved_after(t1) is not None, "solved frames after the flood")
    reader.close()
    stop_legikd(proc)
    sim.terminate()


def run_restart(legik, legikd, scratch):
    sim, command_port, _ = start_sim(legik, scratch, "a", "3.0", 1000)
    proc, port, _, _ = start_legikd(legikd, scratch, command_port, 1.0)
    reader = StreamReader(port)
    check(wait_for(lambda: reader.first_solved_after(0), 10) is not None, "solved before the restarts")
    # (version, first frame number, frame-number range of that emulator run)
    runs = [("4.1", 5, (5, 1000)), ("2.9", 900000, (900000, 10 ** 9))]
    times = []
    for n, (version, first, (lo, hi)) in enumerate(runs):
        handshakes = metric(port, "legik_natnet_handshakes_total")
        models = metric(port, "legik_natnet_model_defs_total")
        sim.send_signal(signal.SIGTERM)
        sim.wait(5)
        time.sleep(0.5)  # the emulator is gone for a while
        sim, _, started = start_sim(legik, scratch, f"r{n}", version, first, command_port)
        got = wait_for(lambda: reader.first_solved_after(started, lambda f: lo <= f["source_frame"] < hi), 5)
        if check(got is not None, f"solved frames from the NatNet {version} emulator"):
            dt = got[0] - started
            times.append(dt)
            print(f"restart {n + 1}: NatNet {version}, frames from {first}: first solved frame "
                  f"{dt * 1000:.0f} ms after the emulator started")
            check(dt < 2.0, f"resumed within 2 s ({dt:.2f} s)")
        check(metric(port, "legik_natnet_handshakes_total") > handshakes, "handshake again")
        check(metric(port, "legik_natnet_model_defs_total") > models, "model definitions requested again")
    time.sleep(0.3)
    reader.close()
    check(reader.error is None, f"the WebSocket client stayed connected ({reader.error})")
    stop_legikd(proc)
    sim.terminate()
    if times:
        print(f"reconnect times: {', '.join(f'{t * 1000:.0f} ms' for t in times)}")


def run_multicast(legik, legikd, scratch):
    """legikd follows `legik natnet-sim --multicast` on a loopback-only group (default NatNet
    ports: the namespace is the test's own)."""
    group = ("239.255.77.1", 1511)
    sim, command_port, _ = start_sim(legik, scratch, "m", "3.1", 500, command_port=1510, multicast=group)
    proc, port, _, data_port = start_legikd(legikd, scratch, command_port, 1.0, multicast=group)
    check(data_port == group[1], f"legikd's data socket is on the group's port ({data_port})")
    reader = StreamReader(port)
    got = wait_for(lambda: reader.first_solved_after(0), 15)
    check(got is not None, "solved frames from the multicast stream")
    time.sleep(1.0)
    reader.close()
    after = [f for _, f in reader.frames if solved(f)]
    numbers = [f["source_frame"] for f in after]
    check(len(after) > 50 and all(b > a for a, b in zip(numbers, numbers[1:])),
          f"multicast frames keep coming in order ({len(after)} solved)")
    hello = reader.hello or {}
    check("NatNet 3.1" in hello.get("source", {}).get("name", ""), f"hello names NatNet 3.1 ({hello.get('source')})")
    check(metric(port, "legik_natnet_malformed_total") == 0, "no malformed datagrams")
    print(f"multicast {group[0]}:{group[1]}: {len(after)} solved frames, first at source frame "
          f"{numbers[0] if numbers else None}", flush=True)
    stop_legikd(proc)
    sim.terminate()


def main():
    legik, legikd, scratch, mode = sys.argv[1:5]
    if mode == "multicast":
        enter_network_namespace("the multicast NatNet test")
    os.makedirs(scratch, exist_ok=True)
    try:
        {"stream": run_stream, "garbage": run_garbage, "restart": run_restart,
         "multicast": run_multicast}[mode](legik, legikd, scratch)
    finally:
        for p in PROCS:
            if p.poll() is None:
                p.kill()
    finish(f"NatNet source ({mode})")


if __name__ == "__main__":
    main()

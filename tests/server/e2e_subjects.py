#!/usr/bin/env python3
"""Several people in one stream through legikd (issue 16), on real trials.

* replay: `legik combine` puts two real gait trials into one recording (B offset 3 m and 0.5 s
  later, labels `A:LKNE`, `B:LKNE`); legikd replaying it at speed max announces both subjects in
  hello, tags every chain with its subject, and each subject's per-joint err_m of every frame
  equals that of its own trial replayed alone, to 0.1 mm; and the same through NatNet: natnet-sim
  serving the recording as two marker sets, each subject calibrated from its own trial (config
  `subjects`). A `subscribe` with `subjects` gets only
  that subject's chains; a subject unknown to the stream is a bad_request naming it.

Usage: e2e_subjects.py LEGIKD LEGIK SCRATCH [DATA]. Loopback only; every wait is bounded."""
import asyncio
import json
import os
import subprocess
import sys
import time

import websockets

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from legikd_harness import check, collect_frames, finish, start  # noqa: E402

URI = "ws://127.0.0.1:{}/stream"
TOL_M = 1e-4


async def whole_pass(port, first, count, subscribe=None):
    """hello and every frame of one pass (seek to frame 0, then source frames first .. first+count-1)."""
    async with websockets.connect(URI.format(port), subprotocols=["legik.v1"], max_queue=None) as ws:
        hello = json.loads(await asyncio.wait_for(ws.recv(), 10))
        if subscribe is not None:
            await ws.send(json.dumps(dict(subscribe, op="subscribe")))
        await ws.send(json.dumps({"op": "seek", "frame": 0}))
        frames, seeked = [], False
        end = time.monotonic() + 90
        while time.monotonic() < end and len(frames) < count:
            msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
            if msg["op"] == "replay":
                seeked = True
            elif msg["op"] == "frame" and seeked:
                if not frames and msg["source_frame"] != first:
                    continue  # solved before the seek took effect
                frames.append(msg)
        return hello, frames


async def ask(port, request):
    """The first reply to `request` that is not a frame or an announcement."""
    async with websockets.connect(URI.format(port), subprotocols=["legik.v1"], max_queue=None) as ws:
        await asyncio.wait_for(ws.recv(), 10)
        await ws.send(json.dumps(request))
        end = time.monotonic() + 10
        while time.monotonic() < end:
            msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
            if msg["op"] not in ("frame", "subjects"):
                return msg
    return {}


def inspect(legik, path):
    out = subprocess.run([legik, "inspect", "--json", path], capture_output=True, text=True, timeout=60)
    check(out.returncode == 0, f"legik inspect {path}: {out.stderr.strip()[-200:]}")
    return json.loads(out.stdout)


def replay(legikd, path, log, first, count, subscribe=None):
    proc, port = start([legikd, "--listen", "127.0.0.1:0", "--status-interval", "0", "--replay", path,
                        "--speed", "max", "--no-loop"], stderr=open(log, "w"))
    try:
        hello, frames = asyncio.run(asyncio.wait_for(whole_pass(port, first, count, subscribe), 120))
        extra = {}
        if subscribe is None:
            extra["unknown"] = asyncio.run(asyncio.wait_for(ask(port, {"op": "subscribe", "subjects": ["Nobody"]}), 30))
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    return hello, frames, extra


def errors(frames, subject):
    """{source frame: {(chain, joint): err_m}} of one subject's chains."""
    out = {}
    for f in frames:
        row = {}
        for c in f["chains"]:
            if c.get("subject", "") != subject:
                continue
            for j in c["joints"]:
                row[(c["name"], j["name"])] = j.get("err_m")
        out[f["source_frame"]] = row
    return out


def compare(both, alone, shift, who, live=False):
    """Every err_m of `alone` (frame k) against `both` (frame k + shift). `live`: a live source may
    drop a frame on a loaded machine; frames within 5 of a dropped one (another warm start) are
    left out, and at most 20 % may be. Enough evidence: at least 50 frames with an err_m compared
    (a loaded machine connects to natnet-sim later, so a live pass may cover only part of the
    trial), and every err_m of every frame not left out found and equal."""
    compared, frames_compared, worst, missing, left_out = 0, 0, 0.0, 0, 0
    for k, row in alone.items():
        other = both.get(k + shift)
        if live and not all(k + shift - d in both for d in range(6)):
            left_out += 1
            continue
        if other is None:
            missing += 1
            continue
        seen = 0
        for key, e in row.items():
            if e is None:
                continue
            got = other.get(key)
            if got is None:
                missing += 1
                continue
            worst = max(worst, abs(got - e))
            compared += 1
            seen += 1
        frames_compared += seen > 0
    enough = frames_compared >= 50 and left_out <= 0.2 * len(alone)
    check(enough and missing == 0 and worst <= TOL_M,
          f"{who}: per-joint err_m of every frame equals its trial replayed alone ({compared} err_m in "
          f"{frames_compared} of {len(alone)} frames compared, {missing} missing, {left_out} frames left out "
          f"after a dropped one, worst difference {worst * 1000:.4f} mm)")


def natnet_pass(legikd, legik, scratch, recording, a, b):
    """natnet-sim serving `recording` (one marker set per subject) -> legikd, each subject
    calibrated from its own trial (config subjects: marker_set + calibration trial, as a lab
    calibrates from a static trial). Returns the frames received, by subject."""
    ready = os.path.join(scratch, "sim.ready")
    if os.path.exists(ready):
        os.remove(ready)
    sim = subprocess.Popen([legik, "natnet-sim", "--unicast", "--local", "127.0.0.1", "--command-port", "0",
                            "--data-port", "0", "--up-axis", "z", "--first-frame", "0", "--ready-file", ready,
                            recording], stderr=open(os.path.join(scratch, "sim.log"), "w"))
    try:
        end = time.monotonic() + 20
        while time.monotonic() < end and not (os.path.exists(ready) and len(open(ready).read().split()) == 2):
            time.sleep(0.02)
        command_port = int(open(ready).read().split()[0])
        config = os.path.join(scratch, "natnet.json")
        with open(config, "w") as f:
            json.dump({"source": {"kind": "natnet", "natnet": {"server": f"127.0.0.1:{command_port}", "unicast": True,
                                                              "local": "127.0.0.1", "up": "z"}},
                       "subjects": [{"name": "A", "marker_set": "A", "calibration": {"trial": a}},
                                    {"name": "B", "marker_set": "B", "calibration": {"trial": b}}],
                       "outputs": {"listen": "127.0.0.1:0"}, "logging": {"status_interval_s": 0}}, f)
        proc, port = start([legikd, "--config", config], stderr=open(os.path.join(scratch, "natnet.log"), "w"))
        try:
            async def collect():
                async with websockets.connect(URI.format(port), subprotocols=["legik.v1"], max_queue=None) as ws:
                    hello = json.loads(await asyncio.wait_for(ws.recv(), 10))
                    return hello, await collect_frames(ws, 6.0)
            hello, frames = asyncio.run(asyncio.wait_for(collect(), 30))
        finally:
            proc.terminate()
            proc.wait(timeout=10)
    finally:
        sim.kill()
        sim.wait()
    return hello, frames


def main():
    legikd, legik, scratch = sys.argv[1:4]
    data = os.environ.get("LEGIK_TEST_DATA") or (sys.argv[4] if len(sys.argv) > 4 else "")
    os.makedirs(scratch, exist_ok=True)
    a = os.path.join(data, "c3d/btk/PiG/PiG_Motion-FlatFoot-Full.c3d")
    b = os.path.join(data, "c3d/btk/PiG/PiG_Motion3_FF.c3d")
    if not (data and os.path.exists(a) and os.path.exists(b)):
        if os.environ.get("LEGIK_REQUIRE_TEST_DATA") == "1":
            check(False, f"shared trials {a}, {b} missing and LEGIK_REQUIRE_TEST_DATA=1")
            finish("subjects")
        print(f"SKIP: the shared real trials are not there ({a}); set LEGIK_TEST_DATA", flush=True)
        sys.exit(77)
    two = os.path.join(scratch, "two.c3d")
    r = subprocess.run([legik, "combine", two, a, b, "--names", "A,B", "--offset", "0,0,0,3,1,0", "--shift", "0,0.5"],
                       capture_output=True, text=True, timeout=120)
    check(r.returncode == 0, f"legik combine: {r.stderr.strip()[-300:]}")
    info_two, info_a, info_b = inspect(legik, two), inspect(legik, a), inspect(legik, b)
    shift = round(0.5 * info_b["rate"])

    hello, frames, extra = replay(legikd, two, os.path.join(scratch, "two.log"), info_two["first_frame"], info_two["frames"])
    names = [s["name"] for s in hello.get("subjects", [])]
    check(names == ["A", "B"], f"hello lists both subjects ({names})")
    check(all(s["chains"] == ["left", "right"] for s in hello.get("subjects", [])),
          f"each subject has its two legs ({[s.get('chains') for s in hello.get('subjects', [])]})")
    check([c.get("subject") for c in hello["chains"]] == ["A", "A", "B", "B"],
          f"every hello chain names its subject ({[c.get('subject') for c in hello['chains']]})")
    check(len(frames) == info_two["frames"], f"the whole combined pass arrived ({len(frames)} of {info_two['frames']})")
    check(all([c.get("subject") for c in f["chains"]] == ["A", "A", "B", "B"] for f in frames),
          "every frame chain names its subject")
    check(extra["unknown"].get("code") == "bad_request" and "Nobody" in extra["unknown"].get("message", ""),
          f"subscribing to an unknown subject names it ({extra['unknown']})")

    _, frames_a, _ = replay(legikd, a, os.path.join(scratch, "a.log"), info_a["first_frame"], info_a["frames"])
    _, frames_b, _ = replay(legikd, b, os.path.join(scratch, "b.log"), info_b["first_frame"], info_b["frames"])
    first_two = frames[0]["source_frame"] if frames else 0
    both = {k - first_two: v for k, v in errors(frames, "A").items()}
    alone = {k - frames_a[0]["source_frame"]: v for k, v in errors(frames_a, frames_a[0]["chains"][0].get("subject", "")).items()} if frames_a else {}
    compare(both, alone, 0, "subject A")
    both = {k - first_two: v for k, v in errors(frames, "B").items()}
    alone = {k - frames_b[0]["source_frame"]: v for k, v in errors(frames_b, frames_b[0]["chains"][0].get("subject", "")).items()} if frames_b else {}
    compare(both, alone, shift, "subject B (3 m away, 0.5 s later)")
    # While B has not come in yet, A's frames are not partial.
    early = [f["status"] for f in frames[:shift]]
    check(early and all(s in ("ok", "degraded") for s in early),
          f"A's frames before B appears are ok, not partial ({sorted(set(early))})")

    # The same through NatNet: two marker sets from natnet-sim, each subject calibrated from its
    # own trial as the replay alone calibrates from it. The first frames legikd solves have no warm
    # start where the replay had one: the comparison starts 10 frames in.
    hello_n, frames_n = natnet_pass(legikd, legik, scratch, two, a, b)
    check([s["name"] for s in hello_n.get("subjects", [])] == ["A", "B"],
          f"NatNet: hello lists the two assets as subjects ({[s['name'] for s in hello_n.get('subjects', [])]})")
    if frames_n:
        skip = frames_n[0]["source_frame"] + 10
        frames_n = [f for f in frames_n if f["source_frame"] >= skip]
        alone = {k - frames_a[0]["source_frame"]: v
                 for k, v in errors(frames_a, frames_a[0]["chains"][0].get("subject", "")).items()}
        got = errors(frames_n, "A")
        compare(got, {k: v for k, v in alone.items() if k >= skip}, 0, "NatNet subject A", live=True)
        alone = {k - frames_b[0]["source_frame"]: v
                 for k, v in errors(frames_b, frames_b[0]["chains"][0].get("subject", "")).items()}
        got = errors(frames_n, "B")
        compare(got, {k: v for k, v in alone.items() if k + shift >= skip}, shift, "NatNet subject B", live=True)
    else:
        check(False, "NatNet: legikd published frames")

    _, only_b, _ = replay(legikd, two, os.path.join(scratch, "only_b.log"), info_two["first_frame"], 50,
                         {"subjects": ["B"]})
    check(only_b and all([c.get("subject") for c in f["chains"]] == ["B", "B"] for f in only_b),
          f"subscribe subjects [B] gets only B's chains ({len(only_b)} frames)")
    finish("subjects")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""End-to-end checks of legikd --record and of determinism, on loopback:

* determinism: a file replayed at `--speed max` while two CPU hogs keep both cores busy: every
  source frame reaches a reading WebSocket client (Debian's python3-websockets) exactly once, none
  is dropped, and the published joints equal what `legik solve` writes for the same file and
  options (joint by joint, frame by frame, to the stream's 1 µm against the C3D's float32; the
  recording, also float32, bit for bit), for the default solve and for the slowest ones (lsq; the
  thesis constrained variant);
* SIGTERM during recording: the C3D reads back (legik inspect --json and the independent reader in
  c3d_check.py) with the stream's labels plus the solved joints and every published frame;
* SIGKILL after > 2 s: the file reads back up to the last flush, header and parameters consistent;
* an unwritable or existing --record path: exit 2 naming it; a disk error later (a file size limit):
  logged, counted in /metrics, legikd keeps serving.

usage: e2e_record.py LEGIKD LEGIK SCRATCH_DIR [SHARED_DATA_DIR]
Every wait is bounded; legikd is killed on any failure.
"""
import asyncio
import json
import os
import resource
import select
import signal
import subprocess
import sys
import time
import urllib.request

import websockets

from legikd_harness import check, finish

# Busy processes beside the determinism replays (the machine this suite runs on may be busy).
HOGS = 2

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import c3d_check  # noqa: E402



def same_at_stream_precision(want, got_m, scale):
    """The stream's metres (6 decimals, docs/stream-protocol.md) against the C3D's float32 in its
    own units: equal to half a micrometre, plus the float32 rounding of the C3D value."""
    return all(abs(g * scale - w) <= 0.5e-6 * scale * (1 + 1e-9) + abs(w) * 2.0 ** -23
               for g, w in zip(got_m, want))


def start_legikd(legikd, log, args, preexec=None):
    proc = subprocess.Popen([legikd, "--listen", "127.0.0.1:0", "--status-interval", "0"] + args,
                            stdout=subprocess.PIPE, stderr=open(log, "w"), preexec_fn=preexec)
    ready, _, _ = select.select([proc.stdout], [], [], 30)
    line = proc.stdout.readline().decode() if ready else ""
    if not line.startswith("legikd listening on "):
        proc.kill()
        raise SystemExit(f"legikd did not start ({line!r}); log: {open(log).read()}")
    return proc, int(line.split()[-1].rsplit(":", 1)[1])


def metrics(port):
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=5) as r:
        text = r.read().decode()
    out = {}
    for line in text.splitlines():
        if line and not line.startswith("#") and "{" not in line:
            name, value = line.split()
            out[name] = float(value)
    return out


def inspect(legik, path):
    out = subprocess.run([legik, "inspect", "--json", path], capture_output=True, text=True, timeout=60)
    check(out.returncode == 0, f"legik inspect {path}: {out.stderr.strip()}")
    return json.loads(out.stdout) if out.returncode == 0 else {"frames": -1, "labels": [], "warnings": []}


def stop(proc, sig=signal.SIGTERM):
    t0 = time.monotonic()
    proc.send_signal(sig)
    try:
        rc = proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
        rc = proc.wait()
    return rc, time.monotonic() - t0


async def collect_pass(port, first, count):
    """Seeks to frame 0 and collects the replay's whole pass (frames first .. first+count-1)."""
    frames, replay = [], {}
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["legik.v1"],
                                  max_queue=None) as ws:
        hello = json.loads(await asyncio.wait_for(ws.recv(), 5))
        await ws.send(json.dumps({"op": "seek", "frame": 0}))
        seeked = False
        end = time.monotonic() + 90
        while time.monotonic() < end:
            msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
            if msg["op"] == "replay":
                seeked, replay = True, msg
            elif msg["op"] == "frame" and seeked:
                if not frames and msg["source_frame"] != first:
                    continue  # solved before the seek took effect
                frames.append(msg)
                if msg["source_frame"] == first + count - 1:
                    break
    return hello, replay, frames


class CpuHogs:
    """`n` busy-looping processes for the duration of a with-block (killed on exit, bounded by
    their own 300 s timeout should this script die first)."""

    def __init__(self, n):
        self.n, self.procs = n, []

    def __enter__(self):
        code = "import time\nend = time.monotonic() + 300\nwhile time.monotonic() < end: pass\n"
        self.procs = [subprocess.Popen([sys.executable, "-c", code]) for _ in range(self.n)]
        return self

    def __exit__(self, *exc):
        for p in self.procs:
            p.kill()
        for p in self.procs:
            p.wait()
        return False


def solved_points(path):
    """{label: [[x,y,z] or None per frame]} of the points of a C3D read by c3d_check."""
    c = c3d_check.read(path)
    check(not c["problems"], f"{path}: header/parameters consistent {c['problems']}")
    out = {}
    for i, label in enumerate(c["labels"]):
        out[label] = [None if s[3] < 0 else s[:3] for s in (frame[i] for frame in c["data"])]
    return c, out


def determinism(legikd, legik, scratch, trial, name, options):
    """legikd's published joints for `trial` == `legik solve trial` with the same options."""
    solved = os.path.join(scratch, f"{name}_solved.c3d")
    rec = os.path.join(scratch, f"{name}_rec.c3d")
    for p in (solved, rec):
        if os.path.exists(p):
            os.remove(p)
    out = subprocess.run([legik, "solve", trial, solved, "--results", os.path.join(scratch, f"{name}_res"),
                          "--quiet"] + options, capture_output=True, text=True, timeout=120)
    if not check(out.returncode == 0, f"{name}: legik solve: {out.stderr.strip()}"):
        return
    info = inspect(legik, trial)
    first, count = info["first_frame"], info["frames"]
    proc, port = start_legikd(legikd, os.path.join(scratch, f"{name}.log"),
                              ["--replay", trial, "--speed", "max", "--no-loop", "--record", rec] + options)
    try:
        # Speed max hands a frame over only once the previous one is published and the client's
        # queue has room: with both cores busy, none may be skipped or dropped.
        with CpuHogs(HOGS):
            before = metrics(port)
            hello, replay, frames = asyncio.run(asyncio.wait_for(collect_pass(port, first, count), 100))
            m = metrics(port)
    finally:
        rc, took = stop(proc)
    dropped = m["legik_frames_dropped_total"] - before["legik_frames_dropped_total"]
    client_drops = m["legik_client_drops_total"] - before["legik_client_drops_total"]
    check(rc == 0 and took < 1.0, f"{name}: SIGTERM -> exit 0 within 1 s (rc {rc}, {took:.2f} s)")
    check(len(frames) == count, f"{name}: the client collected the whole pass ({len(frames)} of {count})")
    seqs = [f["seq"] for f in frames]
    check(all(b - a == 1 for a, b in zip(seqs, seqs[1:])), f"{name}: seq without gaps")
    check([f["source_frame"] for f in frames] == list(range(first, first + len(frames))), f"{name}: every source frame once")
    check(dropped == 0 and client_drops == 0,
          f"{name}: no frame dropped in the compared pass ({dropped:.0f} by the source, {client_drops:.0f} for clients)")
    check(replay.get("speed") == "max", f"{name}: the replay reports speed max ({replay.get('speed')})")
    _, ref = solved_points(solved)
    scale = 1000.0 if info["units"] == "mm" else 1.0
    labels = inspect(legik, rec)["labels"][len(info["labels"]):]
    mismatches, compared = [], 0
    for f in frames:
        k = f["source_frame"] - first
        names = [j for c in f["chains"] for j in c["joints"]]
        for label, joint in zip(labels, names):
            want = ref[label][k]
            got = joint["pos"]
            compared += 1
            if (want is None) != (got is None) or (got is not None and not same_at_stream_precision(want, got, scale)):
                mismatches.append((k, label, want, got))
    check(compared == count * len(labels) and len(labels) >= 6,
          f"{name}: {compared} joint positions compared ({len(labels)} joints x {count} frames)")
    check(not mismatches, f"{name}: published joints == legik solve output to the stream's 1 µm ({len(mismatches)} differ, "
                          f"first {mismatches[:3]})")
    check_recording(legik, rec, info["labels"], labels, int(m["legik_frames_published_total"]), name)
    # The recording's last pass holds the same joints (metres, float32).
    if scale == 1.0:
        c, recorded = solved_points(rec)
        tail = c["frames"] - count
        same = all(recorded[l][tail + k] == ref[l][k] for l in labels for k in range(count))
        check(same, f"{name}: recorded joints == legik solve output, bit for bit")
    print(f"{name}: {len(frames)} frames, {compared} joint positions equal", flush=True)
    return frames, first, os.path.join(scratch, f"{name}_res", "summary.json")


def defaults_match_bench(legik, trial, frames, first, summary_path):
    """legikd with no model flags publishes knee err_m means within 0.5 cm of `legik bench`'s
    best row for the trial (its most accurate model x variant x algorithm), over the frames
    `legik solve` evaluates (after the calibration window)."""
    with open(summary_path) as f:
        summary = json.load(f)
    out = subprocess.run([legik, "bench", trial, "--json"], capture_output=True, text=True, timeout=300)
    if not check(out.returncode == 0, f"legik bench {trial}: {out.stderr.strip()[-300:]}"):
        return
    rows = json.loads(out.stdout)["results"]
    knees = ("LKNE", "RKNE")
    scored = [(sum(r["joints"][k]["mean_m"] for k in knees) / 2, r) for r in rows
              if all(k in r.get("joints", {}) for k in knees)]
    best_mean, best = min(scored, key=lambda x: x[0])
    start = summary["first_evaluated_frame"]
    errs = {k: [] for k in knees}
    for f in frames:
        if f["source_frame"] - first < start:
            continue
        for c in f["chains"]:
            for j in c["joints"]:
                if j["name"] in errs and j.get("err_m") is not None:
                    errs[j["name"]].append(j["err_m"])
    means = {k: sum(v) / len(v) for k, v in errs.items() if v}
    if not check(len(means) == 2, f"legikd published knee err_m for both legs ({sorted(means)})"):
        return
    legikd_mean = sum(means.values()) / 2
    model = frames[-1]["chains"][0]
    print(f"defaults: legikd runs {summary['model']}/{model['algorithm']}: knee err_m mean "
          f"{100 * legikd_mean:.2f} cm (L {100 * means['LKNE']:.2f}, R {100 * means['RKNE']:.2f}); bench best "
          f"{best['model']}/{best['variant']}/{best['algorithm']} {100 * best_mean:.2f} cm", flush=True)
    check(abs(legikd_mean - best_mean) <= 0.005,
          f"legikd's default knee error is within 0.5 cm of bench's best row "
          f"({100 * legikd_mean:.2f} vs {100 * best_mean:.2f} cm)")


def check_recording(legik, rec, marker_labels, joint_labels, published, name):
    info = inspect(legik, rec)
    check(info["labels"] == marker_labels + joint_labels, f"{name}: recording labels = stream labels + joints")
    check(all(l.endswith(("_fabrik", "_ccd", "_analytic", "_lsq")) for l in joint_labels) and joint_labels,
          f"{name}: joints recorded as <label>_<algorithm> ({joint_labels[:4]})")
    check(info["units"] == "m" and not info["warnings"], f"{name}: units m, no reader warnings {info['warnings']}")
    # SIGTERM finalises: the file holds every published frame (the replay has ended: none in flight).
    check(info["frames"] == published, f"{name}: recorded {info['frames']} of {published} published frames")
    c = c3d_check.read(rec)
    check(not c["problems"], f"{name}: independent reader finds header/parameters consistent {c['problems']}")
    check(c["frames"] == info["frames"], f"{name}: both readers agree on the frame count")


async def switch_algorithm(port, algorithm):
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["legik.v1"]) as ws:
        await asyncio.wait_for(ws.recv(), 5)
        await ws.send(json.dumps({"op": "set_algorithm", "algorithm": algorithm}))
        while True:
            msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
            if msg["op"] in ("algorithms", "error"):
                return msg


def sigkill(legikd, legik, scratch):
    rec = os.path.join(scratch, "killed.c3d")
    for p in (rec, os.path.join(scratch, "killed.ccd.c3d")):
        if os.path.exists(p):
            os.remove(p)
    log = os.path.join(scratch, "killed.log")
    proc, port = start_legikd(legikd, log, ["--synthetic", "--record", rec])
    try:
        t0 = time.monotonic()
        reply = asyncio.run(asyncio.wait_for(switch_algorithm(port, "ccd"), 20))
        check(reply.get("op") == "algorithms", f"set_algorithm during recording answered ({reply})")
        time.sleep(max(0.0, 2.6 - (time.monotonic() - t0)))
        flushed = metrics(port)["legik_record_frames_total"]
    finally:
        stop(proc, signal.SIGKILL)
    check("solved with ccd from now on go to" in open(log).read(), "a set_algorithm switch during recording is logged")
    # The switch finished the first file (the old algorithm's joint labels); the frames from the
    # switch on went to a new file named after the new algorithm, which the kill cut short.
    second = os.path.join(scratch, "killed.ccd.c3d")
    first_info, info = inspect(legik, rec), inspect(legik, second)
    stream = [l for l in first_info["labels"] if not l.endswith("_fabrik")]
    first_joints = first_info["labels"][len(stream):]
    check(first_joints and all(l.endswith("_fabrik") for l in first_joints) and
          not any(l.endswith("_ccd") for l in first_info["labels"]),
          f"the first recording's joints are labelled with the algorithm it was solved with ({first_joints[:3]})")
    joints = info["labels"][len(stream):]
    check(info["labels"][:len(stream)] == stream and joints and all(l.endswith("_ccd") for l in joints),
          f"the recording after the switch labels its joints _ccd ({joints[:3]})")
    total = first_info["frames"] + info["frames"]
    check(flushed > 0, f"SIGKILL: at least one flush before the kill ({flushed} frames)")
    check(total >= flushed, f"SIGKILL: the files read back up to the last flush ({total} >= {flushed})")
    check(total <= flushed + 130, f"SIGKILL: no more than the flush after the last metrics ({total})")
    for path, i in ((rec, first_info), (second, info)):
        check(not i["warnings"], f"SIGKILL: our reader sees a consistent {os.path.basename(path)} {i['warnings']}")
        c = c3d_check.read(path)
        check(not c["problems"], f"SIGKILL: independent reader: {os.path.basename(path)} consistent {c['problems']}")
        check(c["frames"] == i["frames"] and c["labels"] == i["labels"], f"SIGKILL: both readers agree on {path}")
    print(f"SIGKILL: {first_info['frames']} + {info['frames']} frames read back from the two files "
          f"({flushed} flushed at the last /metrics)", flush=True)


def bad_paths(legikd, scratch):
    missing = os.path.join(scratch, "no_such_dir", "x.c3d")
    out = subprocess.run([legikd, "--listen", "127.0.0.1:0", "--record", missing], capture_output=True, text=True,
                         timeout=60)
    check(out.returncode == 2 and missing in out.stderr and "cannot create" in out.stderr,
          f"unwritable --record: exit 2 naming it ({out.returncode}, {out.stderr.strip()})")
    existing = os.path.join(scratch, "existing.c3d")
    with open(existing, "w") as f:
        f.write("keep me")
    out = subprocess.run([legikd, "--listen", "127.0.0.1:0", "--record", existing], capture_output=True, text=True,
                         timeout=60)
    check(out.returncode == 2 and "already exists" in out.stderr, f"existing --record file refused ({out.stderr.strip()})")
    check(open(existing).read() == "keep me", "an existing file is left untouched")


def disk_error(legikd, legik, scratch):
    """A file size limit makes the second flush fail: legikd logs, counts and keeps serving."""
    rec = os.path.join(scratch, "full.c3d")
    if os.path.exists(rec):
        os.remove(rec)

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (100 * 1024, resource.RLIM_INFINITY))

    log = os.path.join(scratch, "full.log")
    proc, port = start_legikd(legikd, log, ["--synthetic", "--record", rec], preexec=limit)
    try:
        end = time.monotonic() + 8
        m0 = metrics(port)
        while m0["legik_record_errors_total"] < 1 and time.monotonic() < end:
            time.sleep(0.2)
            m0 = metrics(port)
        time.sleep(0.5)
        m1 = metrics(port)
    finally:
        rc, _ = stop(proc)
    check(m0["legik_record_errors_total"] >= 1, f"disk error counted in /metrics ({m0['legik_record_errors_total']})")
    check(m1["legik_frames_published_total"] > m0["legik_frames_published_total"], "legikd keeps serving")
    check(rc == 0, f"legikd exits 0 after SIGTERM despite the recording error ({rc})")
    check("recording:" in open(log).read(), "the recording error is logged")
    info = inspect(legik, rec)
    check(info["frames"] == m1["legik_record_frames_total"] > 0 and not info["warnings"],
          f"the file keeps the frames flushed before the error ({info['frames']} frames, "
          f"{m1['legik_record_frames_total']} counted, {info['warnings']})")
    check(not c3d_check.read(rec)["problems"], "the file stays consistent after the disk error")


def main():
    legikd, legik, scratch = sys.argv[1:4]
    data = os.environ.get("LEGIK_TEST_DATA") or (sys.argv[4] if len(sys.argv) > 4 else "")
    os.makedirs(scratch, exist_ok=True)
    synth = os.path.join(scratch, "walk.c3d")
    subprocess.run([legik, "synth", synth, "--seconds", "6", "--rate", "100", "--noise-mm", "1", "--seed", "3"],
                   check=True, capture_output=True, timeout=60)
    determinism(legikd, legik, scratch, synth, "synthetic", [])
    determinism(legikd, legik, scratch, synth, "synthetic_tracked_lsq", ["--model", "tracked", "--algorithm", "lsq"])
    determinism(legikd, legik, scratch, synth, "synthetic_constrained_lsq",
                ["--model", "thesis", "--variant", "constrained", "--algorithm", "lsq"])
    real = os.path.join(data, "c3d/btk/PiG/PiG_Motion-FlatFoot-Full.c3d")
    if data and os.path.exists(real):
        # No model flags: legikd's defaults are legik solve's, and the most accurate bench row's.
        result = determinism(legikd, legik, scratch, real, "real_mm", [])
        if result:
            defaults_match_bench(legik, real, *result)
    elif os.environ.get("LEGIK_REQUIRE_TEST_DATA") == "1":
        check(False, f"shared data file {real} missing and LEGIK_REQUIRE_TEST_DATA=1")
    else:
        print("skipping the real-trial determinism check: no shared data", flush=True)
    sigkill(legikd, legik, scratch)
    bad_paths(legikd, scratch)
    disk_error(legikd, legik, scratch)
    finish("recording and determinism")


if __name__ == "__main__":
    main()

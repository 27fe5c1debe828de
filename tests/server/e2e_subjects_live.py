#!/usr/bin/env python3
"""Several people live through NatNet (issue 16): `legik natnet-sim` serves a recording of three
subjects as Motive serves assets (one marker set each, plus `all`) -> legikd --natnet -> a
python3-websockets client. Scripted and bounded (about 16 s of stream):

* player A is in from the start and calibrates live; a wand of props (labels no marker protocol
  matches) is reported in hello as unmatched and legikd keeps running;
* player B's asset appears 5 s in (a new model definition): every client gets a `subjects`
  message with B added, B calibrates on its own while A's frames stay solved and gap-free;
* A's markers vanish for 2 s from 10 s on: A is announced absent and its chains are
  `missing_input`, while B's frames stay solved, `ok`, and the stream gap-free; A comes back with
  its calibration (no second calibrating phase);
* the recording (`outputs.record`) goes on in a second file from B's arrival, whose solved points
  carry each subject's prefix.

Usage: e2e_subjects_live.py LEGIK LEGIKD SCRATCH. Loopback only; every wait is bounded."""
import asyncio
import json
import os
import re
import subprocess
import sys
import time

import websockets

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from legikd_harness import check, finish, start  # noqa: E402

PROCS = []
RATE = 100


def run(cmd, what):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise SystemExit(f"{what}: {r.stderr.strip()[-500:]}")
    return r


def write_wand_trc(path, frames, rate):
    """A TRC of three props markers that no leg marker protocol matches (a calibration wand)."""
    names = ["WandTip", "WandMid", "WandEnd"]
    with open(path, "w") as f:
        f.write(f"PathFileType\t4\t(X/Y/Z)\t{os.path.basename(path)}\n")
        f.write("DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n")
        f.write(f"{rate:.2f}\t{rate:.2f}\t{frames}\t{len(names)}\tmm\t{rate:.2f}\t1\t{frames}\n")
        f.write("Frame#\tTime\t" + "\t\t\t".join(names) + "\t\t\n")
        f.write("\t\t" + "\t".join(f"X{i + 1}\tY{i + 1}\tZ{i + 1}" for i in range(len(names))) + "\n\n")
        for k in range(frames):
            row = [str(k + 1), f"{k / rate:.5f}"]
            for i in range(len(names)):
                row += [f"{-1000.0:.3f}", f"{500.0 + 100.0 * i:.3f}", f"{800.0:.3f}"]
            f.write("\t".join(row) + "\n")


def start_sim(legik, scratch, recording):
    ready = os.path.join(scratch, "sim.ready")
    if os.path.exists(ready):
        os.remove(ready)
    proc = subprocess.Popen([legik, "natnet-sim", "--unicast", "--local", "127.0.0.1", "--command-port", "0",
                             "--data-port", "0", "--rate", str(RATE), "--up-axis", "z",
                             "--subject-appears", "B:5", "--subject-vanishes", "A:10:2",
                             "--ready-file", ready, recording],
                            stderr=open(os.path.join(scratch, "sim.log"), "w"))
    PROCS.append(proc)
    end = time.monotonic() + 20
    while time.monotonic() < end:
        if os.path.exists(ready):
            text = open(ready).read().split()
            if len(text) == 2:
                return proc, int(text[0]), time.monotonic()
        time.sleep(0.02)
    raise SystemExit(f"natnet-sim wrote no ready file within 20 s: {open(os.path.join(scratch, 'sim.log')).read()[-1000:]}")


def start_legikd(legikd, scratch, command_port):
    config = os.path.join(scratch, "legikd.json")
    with open(config, "w") as f:
        json.dump({"source": {"kind": "natnet", "natnet": {"server": f"127.0.0.1:{command_port}", "unicast": True,
                                                          "local": "127.0.0.1", "up": "z"}},
                   "calibration": {"seconds": 1.0},
                   "outputs": {"listen": "127.0.0.1:0", "record": os.path.join(scratch, "live.c3d")},
                   "logging": {"level": "info", "status_interval_s": 0}}, f)
    log_path = os.path.join(scratch, "legikd.log")
    proc, port = start([legikd, "--config", config], stderr=open(log_path, "w"), seconds=30)
    PROCS.append(proc)
    return proc, port, log_path


async def watch(port, until_s):
    """hello, then every message for `until_s` seconds."""
    async with websockets.connect(f"ws://127.0.0.1:{port}/stream", subprotocols=["legik.v1"], max_queue=None) as ws:
        hello = json.loads(await asyncio.wait_for(ws.recv(), 10))
        msgs = []
        end = time.monotonic() + until_s
        while time.monotonic() < end:
            try:
                raw = await asyncio.wait_for(ws.recv(), max(0.01, end - time.monotonic()))
            except asyncio.TimeoutError:
                break
            msgs.append((time.monotonic(), json.loads(raw)))
        return hello, msgs


def chains_of(frame, subject):
    return [c for c in frame["chains"] if c.get("subject") == subject]


def main():
    legik, legikd, scratch = sys.argv[1:4]
    os.makedirs(scratch, exist_ok=True)
    for old in os.listdir(scratch):  # legikd refuses to record over an earlier run's files
        if old.startswith("live.") and old.endswith(".c3d"):
            os.remove(os.path.join(scratch, old))
    a, b = os.path.join(scratch, "a.c3d"), os.path.join(scratch, "b.c3d")
    run([legik, "synth", a, "--seconds", "20", "--rate", str(RATE), "--noise-mm", "1", "--seed", "1"], "synth A")
    run([legik, "synth", b, "--seconds", "20", "--rate", str(RATE), "--noise-mm", "1", "--seed", "2", "--height", "1.6"],
        "synth B")
    wand = os.path.join(scratch, "wand.trc")
    write_wand_trc(wand, 20 * RATE, RATE)
    three = os.path.join(scratch, "three.c3d")
    run([legik, "combine", three, a, b, wand, "--names", "A,B,Wand", "--offset", "0,0,0,2,0,0,0,0,0"], "combine")

    sim, command_port, sim_t0 = start_sim(legik, scratch, three)
    try:
        proc, port, log_path = start_legikd(legikd, scratch, command_port)
        stream_s = time.monotonic() - sim_t0
        # Watch until 14 s of stream: past B's appearance (5 s) and A's return (12 s).
        hello, msgs = asyncio.run(asyncio.wait_for(watch(port, max(1.0, 14.5 - stream_s)), 40))
        alive = proc.poll() is None
        proc.terminate()
        proc.wait(timeout=10)
    finally:
        for p in PROCS:
            if p.poll() is None:
                p.kill()
                p.wait()
    log = open(log_path).read()
    check(alive, "legikd kept running through the scripted scenario")
    subjects = {s["name"]: s for s in hello.get("subjects", [])}
    print(f"hello after {stream_s:.1f} s of stream: subjects "
          f"{[(n, s['state'], s['unmatched']) for n, s in subjects.items()]}", flush=True)
    check("A" in subjects and "B" not in subjects, f"hello lists A, not B yet ({sorted(subjects)})")
    wand_info = subjects.get("Wand", {})
    check(wand_info.get("chains") == [] and wand_info.get("unmatched", 0) == 3,
          f"the props asset is listed unmatched with its 3 labels, not fatal ({wand_info})")
    check(re.search(r"subject Wand: unmatched: .*no known marker set", log) is not None,
          "the unmatched subject is logged with why")

    frames = [(t, m) for t, m in msgs if m["op"] == "frame"]
    announcements = [(t, m) for t, m in msgs if m["op"] == "subjects"]
    seqs = [m["seq"] for _, m in frames]
    gaps = sum(1 for x, y in zip(seqs, seqs[1:]) if y != x + 1)
    check(len(frames) > 5 * RATE and gaps == 0, f"{len(frames)} frames, gap-free through every change ({gaps} gaps)")

    # B appears: announced, then calibrating, then tracking, while A's frames stay solved.
    added = next(((t, m) for t, m in announcements if any(s["name"] == "B" for s in m["subjects"])), None)
    check(added is not None, "a subjects message announces B when its asset appears")
    if added:
        t_add, m_add = added
        check([c.get("subject") for c in m_add["chains"]][:2] == ["A", "A"] and
              [c.get("subject") for c in m_add["chains"]][-2:] == ["B", "B"],
              f"the announcement's chain list appends B's legs after A's ({[c.get('subject') for c in m_add['chains']]})")
        after = [m for t, m in frames if t >= t_add]
        b_cal = [m for m in after if any(c["status"] == "calibrating" for c in chains_of(m, "B"))]
        b_solved = [m for m in after if chains_of(m, "B") and
                    all(c["status"] in ("converged", "degraded") for c in chains_of(m, "B"))]
        check(b_cal and b_solved and b_cal[0]["seq"] < b_solved[0]["seq"],
              f"B calibrates on its own, then is solved ({len(b_cal)} calibrating, {len(b_solved)} solved frames)")
        during = b_cal
        a_ok = [m for m in during if all(c["status"] in ("converged", "degraded") for c in chains_of(m, "A"))]
        check(during and len(a_ok) == len(during) and all(m["status"] in ("ok", "degraded") for m in during),
              f"A stays solved and frames ok while B calibrates ({len(a_ok)} of {len(during)})")

    # A vanishes for 2 s: absent, missing_input, B unaffected; then back without recalibrating.
    absent = next(((t, m) for t, m in announcements
                   if any(s["name"] == "A" and s["state"] == "absent" for s in m["subjects"])), None)
    check(absent is not None, "A is announced absent when its markers vanish")
    if absent:
        t_abs = absent[0]
        back = next(((t, m) for t, m in announcements if t > t_abs and
                     any(s["name"] == "A" and s["state"] == "tracking" for s in m["subjects"])), None)
        check(back is not None and 1.0 < back[0] - t_abs < 3.5,
              f"A is announced tracking again after about 2 s ({(back[0] - t_abs) if back else None})")
        if back:
            gone = [m for t, m in frames if t_abs < t < back[0]]
            a_missing = [m for m in gone if all(c["status"] == "missing_input" for c in chains_of(m, "A"))]
            b_ok = [m for m in gone if all(c["status"] in ("converged", "degraded") for c in chains_of(m, "B"))]
            check(gone and len(a_missing) == len(gone), f"A's chains are missing_input meanwhile ({len(a_missing)} of {len(gone)})")
            check(gone and len(b_ok) == len(gone) and all(m["status"] in ("ok", "degraded") for m in gone),
                  f"B's frames stay solved and ok meanwhile ({len(b_ok)} of {len(gone)}; statuses "
                  f"{sorted(set(m['status'] for m in gone))})")
            later = [m for t, m in frames if t > back[0]]
            check(later and not any(c["status"] == "calibrating" for m in later for c in chains_of(m, "A")),
                  "A resumes with its calibration (no second calibrating phase)")
    # The recording: the frames before B in live.c3d (A's solved points unprefixed: one solved
    # subject), the frames from B's arrival on in a new file whose points name both subjects.
    first = os.path.join(scratch, "live.c3d")
    nxt = [f for f in os.listdir(scratch) if f.startswith("live.") and f.endswith(".c3d") and f != "live.c3d"]
    labels = [json.loads(run([legik, "inspect", "--json", os.path.join(scratch, f)], "inspect").stdout)["labels"]
              for f in ["live.c3d"] + sorted(nxt)] if os.path.exists(first) else []
    check(len(labels) == 2 and any(l.endswith("KNE_fabrik") and ":" not in l for l in labels[0]),
          f"the first recording holds A's solved knee ({[l for l in labels[0] if 'KNE_' in l] if labels else None})")
    check(len(labels) == 2 and nxt == ["live.with-B.c3d"] and "A:LKNE_fabrik" in labels[1] and "B:LKNE_fabrik" in labels[1],
          f"a new recording starts when B arrives, its points prefixed per subject ({sorted(nxt)}: "
          f"{[l for l in labels[1] if 'KNE_' in l] if len(labels) == 2 else None})")
    finish("subjects live")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""legikd as a process at start-up: every bad config (unknown key at any depth, wrong type, value
out of range, unknown name, bad address, JSON syntax, number overflow, missing file) and a port
already in use make it exit with code 2 and one line on stderr naming the JSON path (or the file
or address); and it serves without root (as `nobody` via setpriv when run as root).

usage: e2e_legikd_startup.py LEGIKD SCRATCH_DIR
"""
import json
import os
import pwd
import shutil
import signal
import subprocess
import sys
import tempfile
import urllib.request

from legikd_harness import check, finish, start


# (config text, what stderr must contain)
BAD_CONFIGS = [
    ('{"sourse": {}}', ": /sourse: unknown key (expected one of: markerset,"),
    ('{"outputs": {"lisen": "127.0.0.1:0"}}', ": /outputs/lisen: unknown key (expected one of: listen,"),
    ('{"source": {"synthetic": {"rate": 100}}}', ": /source/synthetic/rate: unknown key"),
    ('{"source": {"natnet": {"sever": "127.0.0.1"}}}', ": /source/natnet/sever: unknown key"),
    ('{"chains": {"left": {"joints": ["LASI", "LKNE"], "constrains": {}}}}', ": /chains/left/constrains: unknown key"),
    ('{"budget_us": "fast"}', ": /budget_us: expected a number"),
    ('{"prewarm_us": -1}', ": /prewarm_us: must be within [0, 100000], got -1"),
    ('{"outputs": {"max_clients": 0}}', ": /outputs/max_clients: must be within [1, 4096], got 0"),
    ('{"outputs": {"ws_queue": 1.5}}', ": /outputs/ws_queue: expected a non-negative integer"),
    ('{"source": {"loop": "yes"}}', ": /source/loop: expected true or false"),
    ('{"algorithm": "magic"}', ': /algorithm: unknown value "magic" (expected one of: fabrik, ccd, analytic, lsq)'),
    ('{"solver": {"tolerance": 0}}', ": /solver/tolerance: value 0 is out of range (0.0, 0.1]"),
    ('{"outputs": {"listen": "0.0.0.0.1:80"}}', ': /outputs/listen: "0.0.0.0.1" is not an IP address'),
    ('{"outputs": {"listen": "127.0.0.1"}}', ': /outputs/listen: "127.0.0.1" must be HOST:PORT'),
    ('{"outputs": {"udp": ["example.com:9000"]}}', ': /outputs/udp/0: "example.com" is not an IPv4 address'),
    ('{"outputs": {"allowed_origins": "*"}}', ": /outputs/allowed_origins: expected an array of strings"),
    ('{\n  "model": "thesis",,\n}', ": invalid JSON: parse error at line 2, column 21"),
    ('{"source": {"speed": 1e400}}', ": invalid JSON: number overflow parsing '1e400'"),
    ('[1]', ": expected a JSON object"),
]




def run(cmd, timeout=30):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def bad_configs(legikd, scratch):
    for i, (text, expected) in enumerate(BAD_CONFIGS):
        path = os.path.join(scratch, f"bad-{i}.json")
        with open(path, "w") as f:
            f.write(text)
        out = run([legikd, "--config", path])
        lines = out.stderr.strip().splitlines()
        check(out.returncode == 2 and len(lines) == 1 and lines[0].startswith(f"legikd: {path}{expected}"),
              f"exit 2, one line naming the path: {expected.strip(': ')} (rc {out.returncode}: {out.stderr.strip()})")
        check(out.stdout == "", f"nothing on stdout for bad config {i}")
    missing = os.path.join(scratch, "no-such-config.json")
    out = run([legikd, "--config", missing])
    check(out.returncode == 2 and out.stderr.strip() == f"legikd: cannot read config file {missing}",
          f"a missing config file: exit 2 naming it ({out.stderr.strip()})")
    out = run([legikd, "--ws-queue", "5000"])
    check(out.returncode == 2 and "/outputs/ws_queue: must be within [1, 1024], got 5000" in out.stderr,
          f"a flag goes through the same checks ({out.stderr.strip()})")
    out = run([legikd, "--prewarm-us", "-5"])
    check(out.returncode == 2 and "--prewarm-us" in out.stderr and "-5" in out.stderr,
          f"a bad --prewarm-us: exit 2 naming the flag and the value ({out.stderr.strip()})")


def stop(proc):
    proc.send_signal(signal.SIGTERM)
    try:
        return proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        return None


def port_in_use(legikd):
    first, port = start([legikd, "--listen", "127.0.0.1:0", "--status-interval", "0"])
    try:
        out = run([legikd, "--listen", f"127.0.0.1:{port}"])
        check(out.returncode == 2 and f"cannot listen on 127.0.0.1:{port}" in out.stderr,
              f"a port in use: exit 2 naming the address ({out.stderr.strip().splitlines()[-1:]})")
    finally:
        stop(first)


def uid_of(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("Uid:"):
                return int(line.split()[2])  # effective
    return -1


def without_root(legikd):
    """Serves /health and shuts down cleanly as an unprivileged user."""
    cmd, copy_dir = [legikd], None
    if os.geteuid() == 0:
        check(shutil.which("setpriv") is not None, "setpriv is there to drop root (util-linux)")
        nobody = pwd.getpwnam("nobody")
        # A copy in a world-readable folder: the build tree may sit under a private home.
        copy_dir = tempfile.mkdtemp(prefix="legikd-nobody-")
        os.chmod(copy_dir, 0o755)
        shutil.copy2(legikd, os.path.join(copy_dir, "legikd"))
        cmd = ["setpriv", f"--reuid={nobody.pw_uid}", f"--regid={nobody.pw_gid}", "--clear-groups",
               os.path.join(copy_dir, "legikd")]
    try:
        proc, port = start(cmd + ["--listen", "127.0.0.1:0", "--status-interval", "0"],
                           env=dict(os.environ, HOME="/nonexistent"))
        uid = uid_of(proc.pid)
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=5) as r:
            health = json.loads(r.read())
        check(uid != 0 and health["status"] == "ok", f"legikd serves /health as uid {uid} (not root)")
        rc = stop(proc)
        check(rc == 0, f"and exits 0 on SIGTERM (got {rc})")
    finally:
        if copy_dir:
            shutil.rmtree(copy_dir, ignore_errors=True)


def main():
    legikd, scratch = sys.argv[1], sys.argv[2]
    os.makedirs(scratch, exist_ok=True)
    bad_configs(legikd, scratch)
    port_in_use(legikd)
    without_root(legikd)
    finish("start-up")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""A NatNet 3.0 unicast client written for legik's tests (loopback only).

It follows the handshake of NaturalPoint's sample NatNetClient.py (read for behaviour only):
a command socket bound to an ephemeral port sends NAT_CONNECT, gets NAT_SERVERINFO, asks for
the model definitions, then receives the frames on that same command socket while sending
NAT_KEEPALIVE, and asks for the model definitions again when a frame says the tracked models
changed. It prints one JSON object per line: the server info, each model def and the frames.
"""
import json
import math
import socket
import struct
import sys
import time

NAT_CONNECT, NAT_SERVERINFO, NAT_REQUEST_MODELDEF, NAT_MODELDEF = 0, 1, 4, 5
NAT_FRAMEOFDATA, NAT_KEEPALIVE = 7, 10


class Cursor:
    def __init__(self, data):
        self.data, self.at = data, 0

    def take(self, fmt):
        values = struct.unpack_from("<" + fmt, self.data, self.at)
        self.at += struct.calcsize("<" + fmt)
        return values if len(values) > 1 else values[0]

    def skip(self, size, count):
        self.at += size * count

    def cstr(self):
        end = self.data.index(b"\0", self.at)
        text = self.data[self.at:end].decode("utf-8")
        self.at = end + 1
        return text


def packet(message_id, payload=b""):
    return struct.pack("<HH", message_id, len(payload)) + payload


def connect_payload():
    # Like the 4.x sample: an sSender ("Ping", zero versions), then connection options.
    name = b"Ping".ljust(256, b"\0")
    return name + bytes(8) + bytes([0, 3, 0, 0, 0]) + b"\0\0"


def server_info(c):
    name = c.data[c.at:c.at + 256].split(b"\0", 1)[0].decode()
    c.at += 256
    app, natnet = c.take("4B"), c.take("4B")
    return {"app_name": name, "app_version": list(app), "natnet_version": list(natnet)}


def model_def(c):
    sets = []
    for _ in range(c.take("i")):
        kind = c.take("i")
        if kind != 0:
            raise ValueError("unexpected dataset type %d" % kind)
        name = c.cstr()
        sets.append({"name": name, "markers": [c.cstr() for _ in range(c.take("i"))]})
    return sets


def frame_30(c):
    number = c.take("i")
    sets = []
    for _ in range(c.take("i")):
        name = c.cstr()
        markers = [list(c.take("3f")) for _ in range(c.take("i"))]
        # JSON has no NaN: a missing marker is [null, null, null].
        markers = [[None if math.isnan(v) else v for v in m] for m in markers]
        sets.append({"name": name, "markers": markers})
    c.skip(12, c.take("i"))  # legacy other markers
    c.skip(38, c.take("i"))  # rigid bodies: id, pos, quat, mean error, params
    for _ in range(c.take("i")):  # skeletons
        c.take("i")
        c.skip(38, c.take("i"))
    labeled = []
    for _ in range(c.take("i")):
        mid, x, y, z, size, params, residual = c.take("i4fhf")
        labeled.append({"id": mid, "pos": [x, y, z]})
    for _ in range(2):  # force plates, devices
        for _ in range(c.take("i")):
            c.take("i")
            for _ in range(c.take("i")):
                c.skip(4, c.take("i"))
    c.take("II")  # timecode
    timestamp = c.take("d")
    c.take("3Q")
    params, eod = c.take("hi")
    if eod != 0 or c.at != len(c.data):
        raise ValueError("frame not consumed exactly")
    return {"frame_number": number, "timestamp": timestamp, "marker_sets": sets,
            "labeled_markers": labeled, "params": params}


def main():
    port, want = int(sys.argv[1]), int(sys.argv[2])
    deadline = time.time() + 15.0
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.5)
    server = ("127.0.0.1", port)
    sock.sendto(packet(NAT_CONNECT, connect_payload()), server)
    frames, asked = 0, False
    while frames < want and time.time() < deadline:
        try:
            data = sock.recv(65536)
        except socket.timeout:
            sock.sendto(packet(NAT_CONNECT if not asked else NAT_KEEPALIVE), server)
            continue
        message_id, size = struct.unpack_from("<HH", data)
        c = Cursor(data[4:4 + size])
        if message_id == NAT_SERVERINFO:
            print(json.dumps({"server_info": server_info(c)}), flush=True)
            sock.sendto(packet(NAT_REQUEST_MODELDEF), server)
            asked = True
        elif message_id == NAT_MODELDEF:
            print(json.dumps({"model_def": model_def(c)}), flush=True)
        elif message_id == NAT_FRAMEOFDATA:
            frame = frame_30(c)
            print(json.dumps({"frame": frame}), flush=True)
            frames += 1
            sock.sendto(packet(NAT_KEEPALIVE), server)
            if frame["params"] & 0x02:  # tracked models changed: ask for the new definitions
                sock.sendto(packet(NAT_REQUEST_MODELDEF), server)
    return 0 if frames >= want else 1


if __name__ == "__main__":
    sys.exit(main())

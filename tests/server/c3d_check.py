"""A small C3D reader written from the format description (independent of protocol/c3d_file.hpp),
for the end-to-end tests: Intel processor only (what legikd and `legik solve` write). It checks the
header against the parameters the way other readers rely on them and returns the points.
"""
import math
import struct


class C3dError(Exception):
    pass


def _params(data, start):
    """{(GROUP, PARAM): (type, dims, raw bytes)} walked by each item's next-offset."""
    if data[start + 3] != 84:
        raise C3dError(f"processor byte {data[start + 3]} is not Intel (84)")
    blocks = data[start + 2]
    end = start + blocks * 512
    groups, params = {}, {}
    pos = start + 4
    while pos + 2 <= end:
        name_len = struct.unpack_from("b", data, pos)[0]
        gid = struct.unpack_from("b", data, pos + 1)[0]
        if name_len == 0:
            break
        n = abs(name_len)
        name = data[pos + 2:pos + 2 + n].decode("ascii")
        at = pos + 2 + n
        nxt = struct.unpack_from("<H", data, at)[0]
        if gid < 0:
            groups[-gid] = name
        else:
            typ = struct.unpack_from("b", data, at + 2)[0]
            ndim = data[at + 3]
            dims = list(data[at + 4:at + 4 + ndim])
            size = (1 if typ == -1 else typ) * math.prod(dims)
            raw = data[at + 4 + ndim:at + 4 + ndim + size]
            params[(gid, name)] = (typ, dims, raw)
        if nxt == 0:
            break
        pos = at + nxt
    return blocks, {(groups.get(g, "?"), p): v for (g, p), v in params.items()}


def _value(p):
    typ, dims, raw = p
    if typ == 2:
        return list(struct.unpack(f"<{len(raw) // 2}h", raw))
    if typ == 4:
        return list(struct.unpack(f"<{len(raw) // 4}f", raw))
    if typ == -1:
        if len(dims) < 2:
            return [raw.decode("ascii").rstrip()]
        w = dims[0]
        return [raw[i:i + w].decode("ascii").rstrip() for i in range(0, len(raw), w)]
    return list(raw)


def read(path):
    """Returns a dict: points, frames, rate, labels, units, data (frames x points x 4 floats; analog
    words are skipped),
    problems (every header/parameter inconsistency found, empty for a consistent file)."""
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 512 or data[1] != 0x50:
        raise C3dError(f"{path}: not a C3D file")
    pblock = data[0]
    npoints, nanalog, first, last = struct.unpack_from("<4H", data, 2)
    scale = struct.unpack_from("<f", data, 12)[0]
    dstart = struct.unpack_from("<H", data, 16)[0]
    rate = struct.unpack_from("<f", data, 20)[0]
    blocks, params = _params(data, (pblock - 1) * 512)
    problems = []

    def param(g, p):
        if (g, p) not in params:
            problems.append(f"{g}:{p} missing")
            return None
        return _value(params[(g, p)])

    frames = last - first + 1 if last >= first else 0
    if last == 65535 and ("TRIAL", "ACTUAL_END_FIELD") in params:
        lo, hi = (v & 0xFFFF for v in param("TRIAL", "ACTUAL_END_FIELD")[:2])
        frames = (lo | (hi << 16)) - first + 1
    used = param("POINT", "USED")
    if used is not None and used[0] & 0xFFFF != npoints:
        problems.append(f"POINT:USED {used[0]} != header points {npoints}")
    pframes = param("POINT", "FRAMES")
    if pframes is not None:
        pf = pframes[0] & 0xFFFF if params[("POINT", "FRAMES")][0] == 2 else int(pframes[0])
        if pf != frames:
            problems.append(f"POINT:FRAMES {pf} != header frames {frames}")
    ds = param("POINT", "DATA_START")
    if ds is not None and ds[0] != dstart:
        problems.append(f"POINT:DATA_START {ds[0]} != header {dstart}")
    if dstart < pblock + blocks:
        problems.append(f"data block {dstart} inside the parameter section (ends at {pblock + blocks})")
    asamples = struct.unpack_from("<H", data, 18)[0]
    aused = _value(params[("ANALOG", "USED")])[0] if ("ANALOG", "USED") in params else 0
    if nanalog != aused * asamples and not (nanalog == 0 and aused == 0):
        problems.append(f"header analog words {nanalog} != ANALOG:USED {aused} x {asamples} samples")
    if scale >= 0:
        problems.append(f"scale {scale} is not float storage")
    labels = []
    for key in ["LABELS"] + [f"LABELS{i}" for i in range(2, 10)]:
        if ("POINT", key) in params:
            labels += _value(params[("POINT", key)])
    labels = labels[:npoints]
    if len(labels) != npoints:
        problems.append(f"{len(labels)} labels for {npoints} points")
    frame_bytes = (npoints * 4 + nanalog) * 4
    offset = (dstart - 1) * 512
    if offset + frames * frame_bytes > len(data):
        problems.append(f"{frames} frames declared, the file holds {(len(data) - offset) // max(1, frame_bytes)}")
        frames = (len(data) - offset) // max(1, frame_bytes)
    points = []
    for k in range(frames):
        vals = struct.unpack_from(f"<{npoints * 4}f", data, offset + k * frame_bytes)
        points.append([vals[i * 4:i * 4 + 4] for i in range(npoints)])
    units = param("POINT", "UNITS")
    return {"points": npoints, "frames": frames, "rate": rate, "labels": labels,
            "units": units[0] if units else "", "data": points, "problems": problems}

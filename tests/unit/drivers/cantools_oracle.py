#!/usr/bin/env python3
"""Cross-checks contactd's DBC reader and codec against cantools, an
independent implementation, through build/bin/contactd-dbc.

  1. the rig DBC: random in-range values encoded by cantools, decoded by
     `contactd-dbc decode`; and `contactd-dbc encode` compared byte for byte
     with cantools' encoding;
  2. randomly generated DBCs (std/ext ids, classic/FD, Intel/Motorola,
     signed/unsigned, 1..64-bit, factor/offset, float/double, multiplexing),
     written as DBC text, loaded by both, random frames decoded by both,
     some frames encoded by both;
  3. a self-check that the comparison does report a one-LSB difference.

Exits non-zero on any difference.  Run from the repository root."""
import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile

import cantools

TOOL = os.environ.get("CONTACTD_DBC", "build/bin/contactd-dbc")
FD_LENS = [12, 16, 20, 24, 32, 48, 64]


def close(a, b, scale):
    if a is None or b is None:
        return a is None and b is None
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    tol = 1e-12 * max(abs(a), abs(b)) + 1e-12 * abs(scale)
    return abs(a - b) <= tol


def expected(msg, data):
    out = msg.decode(data, decode_choices=False, scaling=True)
    res = {}
    for k, v in out.items():
        v = float(v)
        res[k] = None if (math.isnan(v) or math.isinf(v)) else v
    return res


def run_decode(dbc_path, lines):
    with tempfile.NamedTemporaryFile("w", suffix=".log", delete=False) as f:
        f.write("".join(lines))
        log = f.name
    try:
        p = subprocess.run([TOOL, "decode", dbc_path, log], capture_output=True, text=True)
    finally:
        os.unlink(log)
    if p.returncode != 0:
        raise SystemExit(f"contactd-dbc decode failed ({p.returncode}): {p.stderr.strip()}")
    return [json.loads(l) for l in p.stdout.splitlines()]


def candump_line(msg, data, t, iface="vcan0"):
    ident = f"{msg.frame_id:08X}" if msg.is_extended_frame else f"{msg.frame_id:03X}"
    sep = "##1" if msg.is_fd else "#"
    return f"({t:.6f}) {iface} {ident}{sep}{data.hex().upper()}\n"


def compare_decoded(db, msgs_data, got, where, quiet=False):
    bad = 0
    say = (lambda *a: None) if quiet else print
    if len(got) != len(msgs_data):
        say(f"{where}: {len(got)} JSON objects for {len(msgs_data)} frames")
        return 1
    for (msg, data), g in zip(msgs_data, got):
        want = expected(msg, data)
        if g.get("message") != msg.name or g.get("id") != msg.frame_id:
            say(f"{where}: frame {data.hex()} decoded as {g.get('message')} / {g.get('id')}, want {msg.name}")
            bad += 1
            continue
        sig = g["signals"]
        if set(sig) != set(want):
            say(f"{where}: {msg.name} signals {sorted(sig)} != cantools {sorted(want)}")
            bad += 1
            continue
        for name, w in want.items():
            s = msg.get_signal_by_name(name)
            if not close(sig[name], w, s.scale):
                say(f"{where}: {msg.name}.{name} data {data.hex()}: contactd {sig[name]!r}, cantools {w!r}")
                bad += 1
    return bad


def compare_encode(dbc_path, msg, values, where):
    """contactd-dbc encode vs cantools encode of the same physical values.
    Physical values are doubles in contactd, so only raw values below 2^53
    (exact in a double) are compared; decoding covers the wider ones."""
    raw = msg.encode(values, scaling=True, padding=False, strict=False)
    raws = msg.decode(raw, decode_choices=False, scaling=False)
    if any(not msg.get_signal_by_name(k).is_float and abs(v) >= 2 ** 53 for k, v in raws.items()):
        return 0
    args = [TOOL, "encode", dbc_path, msg.name] + [f"{k}={v!r}" for k, v in values.items()]
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != 0:
        print(f"{where}: contactd-dbc encode {msg.name} failed: {p.stderr.strip()}")
        return 1
    frame = p.stdout.split()[2]
    hexdata = frame.split("##")[1][1:] if "##" in frame else frame.split("#")[1]
    want = msg.encode(values, scaling=True, padding=False, strict=False).hex().upper()
    if hexdata != want:
        print(f"{where}: encode {msg.name} {values}: contactd {hexdata}, cantools {want}")
        return 1
    return 0


# ------------------------------------------------------------------ rig DBC

def check_rig(rng, n_frames):
    path = "config/rig.dbc"
    db = cantools.database.load_file(path, strict=True)
    frames, lines = [], []
    for i in range(n_frames):
        msg = rng.choice(db.messages)
        vals = {}
        for s in msg.signals:
            lo, hi = s.minimum, s.maximum
            raw_lo = math.ceil((lo - s.offset) / s.scale)
            raw_hi = math.floor((hi - s.offset) / s.scale)
            vals[s.name] = rng.randint(raw_lo, raw_hi)
        data = msg.encode(vals, scaling=False)
        frames.append((msg, data))
        lines.append(candump_line(msg, data, 1700000000 + i * 125e-6, "vcan%d" % (i % 4)))
    bad = compare_decoded(db, frames, run_decode(path, lines), "rig")
    for msg, data in frames[:8]:
        vals = msg.decode(data, decode_choices=False)
        bad += compare_encode(path, msg, vals, "rig")
    return bad


# -------------------------------------------------------------- random DBCs

def phys_bits(order, start, length):
    if order == "little_endian":
        return [start + k for k in range(length)]
    p = (start // 8) * 8 + 7 - start % 8
    out = []
    for q in range(p, p + length):
        out.append((q // 8) * 8 + 7 - q % 8)
    return out


def random_signal(rng, name, nbytes, used, allow_float=True):
    for _ in range(200):
        kind = rng.random()
        if allow_float and kind < 0.08:
            length, vt = 32, 1
        elif allow_float and kind < 0.12 and nbytes >= 8:
            length, vt = 64, 2
        else:
            length, vt = rng.choice([1, 2, 3, 4, 7, 8, 9, 12, 16, 20, 24, 31, 32, 33, 48, 63, 64]), 0
        if length > nbytes * 8:
            continue
        order = rng.choice(["little_endian", "big_endian"])
        if order == "little_endian":
            start = rng.randint(0, nbytes * 8 - length)
        else:
            p = rng.randint(0, nbytes * 8 - length)
            start = (p // 8) * 8 + 7 - p % 8
        bits = phys_bits(order, start, length)
        if any(b in used for b in bits):
            continue
        used.update(bits)
        signed = rng.random() < 0.5 if vt == 0 else True
        factor = rng.choice([1, 1, 0.5, 0.1, 0.001, 2, 1e-7, 0.25, 3, -1])
        offset = rng.choice([0, 0, 0, 10, -40, 0.5, 1000])
        if rng.random() < 0.3:
            mn, mx = sorted([rng.uniform(-1000, 1000), rng.uniform(-1000, 1000)])
            mn, mx = round(mn, 3), round(mx, 3)
        else:
            mn, mx = 0, 0
        return dict(name=name, start=start, length=length, order=order, signed=signed, vt=vt,
                    factor=factor, offset=offset, min=mn, max=mx)
    return None


def dbc_text(msgs):
    # Statements contactd skips are mixed in, in the order DBC files use.
    out = ['VERSION ""', "", "NS_ :", "\tCM_", "\tBA_DEF_", "\tBA_", "\tVAL_", "\tSIG_GROUP_",
           "\tSIG_VALTYPE_", "", "BS_:", "", "BU_: TX RX", "",
           'VAL_TABLE_ OnOff 1 "on" 0 "off" ;', ""]
    for m in msgs:
        ident = m["id"] | (0x80000000 if m["ext"] else 0)
        out.append(f"BO_ {ident} {m['name']}: {m['len']} TX")
        for s in m["signals"]:
            mux = ""
            if s.get("switch"):
                mux = " M"
            elif "mux" in s:
                mux = f" m{s['mux']}"
            o = 1 if s["order"] == "little_endian" else 0
            sg = "-" if s["signed"] else "+"
            out.append(f" SG_ {s['name']}{mux} : {s['start']}|{s['length']}@{o}{sg} "
                       f"({s['factor']!r},{s['offset']!r}) [{s['min']!r}|{s['max']!r}] \"u\" RX")
        out.append("")
    for m in msgs:
        ident = m["id"] | (0x80000000 if m["ext"] else 0)
        out.append(f"BO_TX_BU_ {ident} : TX,RX;")
    out.append('CM_ "random database; contains a ; inside a string";')
    for m in msgs:
        ident = m["id"] | (0x80000000 if m["ext"] else 0)
        out.append(f'CM_ BO_ {ident} "comment over\ntwo lines; with \\"quotes\\"";')
        for sg in m["signals"]:
            out.append(f'CM_ SG_ {ident} {sg["name"]} "signal comment";')
    out.append('BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;')
    out.append('BA_DEF_ SG_ "GenSigStartValue" INT 0 100000;')
    out.append('BA_DEF_ "DBName" STRING ;')
    out.append('BA_DEF_ BO_ "VFrameFormat" ENUM "StandardCAN","ExtendedCAN","reserved","reserved",'
               '"reserved","reserved","reserved","reserved","reserved","reserved","reserved",'
               '"reserved","reserved","reserved","StandardCAN_FD","ExtendedCAN_FD";')
    out.append('BA_DEF_DEF_ "VFrameFormat" "StandardCAN";')
    out.append('BA_DEF_DEF_ "GenMsgCycleTime" 100;')
    out.append('BA_DEF_DEF_ "GenSigStartValue" 0;')
    out.append('BA_DEF_DEF_ "DBName" "";')
    out.append('BA_ "DBName" "random";')
    for m in msgs:
        ident = m["id"] | (0x80000000 if m["ext"] else 0)
        if m["fd"]:
            out.append(f'BA_ "VFrameFormat" BO_ {ident} {15 if m["ext"] else 14};')
        out.append(f'BA_ "GenMsgCycleTime" BO_ {ident} 10;')
        if m["signals"]:
            out.append(f'BA_ "GenSigStartValue" SG_ {ident} {m["signals"][0]["name"]} 1;')
    for m in msgs:
        ident = m["id"] | (0x80000000 if m["ext"] else 0)
        for sg in m["signals"]:
            if sg["length"] == 1 and not sg["vt"]:
                out.append(f'VAL_ {ident} {sg["name"]} 1 "on" 0 "off" ;')
        if m["signals"]:
            out.append(f'SIG_GROUP_ {ident} Grp{m["name"]} 1 : {m["signals"][0]["name"]};')
    for m in msgs:
        ident = m["id"] | (0x80000000 if m["ext"] else 0)
        for s in m["signals"]:
            if s["vt"]:
                out.append(f"SIG_VALTYPE_ {ident} {s['name']} : {s['vt']};")
    return "\n".join(out) + "\n"


def random_dbc(rng, k):
    msgs, ids = [], set()
    for i in range(rng.randint(1, 6)):
        ext = rng.random() < 0.3
        while True:
            ident = rng.randint(0, 0x1FFFFFFF if ext else 0x7FF)
            if (ext, ident) not in ids:
                ids.add((ext, ident))
                break
        fd = rng.random() < 0.5
        nbytes = rng.choice(FD_LENS + [8]) if fd else rng.randint(1, 8)
        used, sigs = set(), []
        muxed = rng.random() < 0.25 and nbytes >= 2
        if muxed:
            order = rng.choice(["little_endian", "big_endian"])
            sw = dict(name=f"M{i}_SW", start=0 if order == "little_endian" else 7, length=4, order=order,
                      signed=False, vt=0, factor=1, offset=0, min=0, max=0, switch=True)
            used.update(phys_bits(order, sw["start"], 4))
            sigs.append(sw)
        for j in range(rng.randint(1, 8)):
            s = random_signal(rng, f"S{i}_{j}", nbytes, used)
            if s is None:
                break
            if muxed and rng.random() < 0.6:
                s["mux"] = rng.randint(0, 2)
            sigs.append(s)
        msgs.append(dict(id=ident, ext=ext, fd=fd, len=nbytes, name=f"MSG{k}_{i}", signals=sigs))
    return msgs


def frame_for(rng, msg, m):
    if any(s.get("switch") for s in m["signals"]):
        sw = next(s for s in m["signals"] if s.get("switch"))
        ids = sorted({i for s in msg.signals if s.multiplexer_ids for i in s.multiplexer_ids})
        v = rng.choice(ids) if ids else rng.randint(0, 2)
        vals = {sw["name"]: v}
        for s in msg.signals:
            if s.name == sw["name"]:
                continue
            if s.multiplexer_ids is None or v in s.multiplexer_ids:
                if s.is_float:
                    vals[s.name] = rng.uniform(-1e3, 1e3)
                else:
                    lo = -(1 << (s.length - 1)) if s.is_signed else 0
                    hi = (1 << (s.length - 1)) - 1 if s.is_signed else (1 << s.length) - 1
                    vals[s.name] = rng.randint(lo, hi)
        return msg.encode(vals, scaling=False, strict=False)
    return bytes(rng.getrandbits(8) for _ in range(m["len"]))


def check_random(rng, n_dbcs, n_frames):
    bad = 0
    with tempfile.TemporaryDirectory() as d:
        for k in range(n_dbcs):
            spec = random_dbc(rng, k)
            path = os.path.join(d, f"r{k}.dbc")
            with open(path, "w") as f:
                f.write(dbc_text(spec))
            db = cantools.database.load_file(path, strict=True)
            bym = {m.name: m for m in db.messages}
            frames, lines = [], []
            for i in range(n_frames):
                m = rng.choice(spec)
                msg = bym[m["name"]]
                if msg.is_fd != m["fd"] or msg.length != m["len"]:
                    print(f"r{k}: cantools read {msg.name} as fd={msg.is_fd} len={msg.length}")
                    bad += 1
                data = frame_for(rng, msg, m)
                frames.append((msg, data))
                lines.append(candump_line(msg, data, 1 + i * 1e-3))
            bad += compare_decoded(db, frames, run_decode(path, lines), f"r{k}.dbc")
            for msg, data in frames[:3]:
                vals = msg.decode(data, decode_choices=False)
                if any(isinstance(v, float) and not math.isfinite(v) for v in vals.values()):
                    continue
                bad += compare_encode(path, msg, vals, f"r{k}.dbc")
            if bad:
                print(f"--- r{k}.dbc ---\n" + open(path).read())
                break
    return bad


def self_check():
    """The comparison must see a one-LSB difference."""
    db = cantools.database.load_file("config/rig.dbc")
    msg = db.get_message_by_name("SHOULDER_HUB")
    data = bytearray(msg.encode({s.name: 0 for s in msg.signals}))
    got = run_decode("config/rig.dbc", [candump_line(msg, bytes(data), 1.0)])
    data[3] ^= 1  # J2_POS bit 8
    return compare_decoded(db, [(msg, bytes(data))], got, "self-check", quiet=True) > 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--dbcs", type=int, default=40)
    ap.add_argument("--frames", type=int, default=60)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    bad = check_rig(rng, 200)
    bad += check_random(rng, a.dbcs, a.frames)
    if not self_check():
        print("self-check: a one-LSB difference went unnoticed")
        bad += 1
    if bad:
        print(f"cantools oracle: {bad} difference(s)")
        return 1
    print(f"cantools oracle: rig DBC (200 frames) and {a.dbcs} random DBCs x {a.frames} frames agree "
          f"with cantools {cantools.__version__}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

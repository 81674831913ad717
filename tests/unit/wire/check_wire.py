#!/usr/bin/env python3
"""wire/lcmwire.py against wire/reasm.c and against liblcm (run by
build/bin/test_wire inside a private network namespace).

  check_wire.py WIRE_FEED SIGNED SEED

1. The same datagram sequences through the C reassembler (WIRE_FEED, a
   filter) and the Python one: every message handed on and every counter
   must agree. The sequences are valid fragmentations of random messages
   with random edits (swaps, repeats, removals, a header field set to any
   value, truncations), several senders at once (more than the slots, so
   messages are evicted), short messages with good and bad channels, random
   bytes, the two datagrams that crashed liblcm, and expiries; channels
   beginning with Z are not listened to.
2. Sockets: the `lcm` package (liblcm) publishes and lcmwire.Receiver
   receives, short and fragmented messages; lcmwire.Sender publishes and
   liblcm receives the same bytes; a receiver keeps running through both
   crafted datagrams.
3. Signatures: the messages wire/sign.c signed (SIGNED: "channel hex" per
   line, with the seed file SEED) verify with lcmwire.Verifier; every one
   with a bit flipped, or on another channel, does not; and Python, signing
   its own construction of the signed bytes with the same seed, gets the
   same signatures (Ed25519 is deterministic).
"""
import os
import random
import struct
import subprocess
import sys
import time

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
sys.path.insert(0, os.path.join(REPO, "wire"))
import lcmwire  # noqa: E402

FAILS = []
MAX = 5000


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        FAILS.append(what)


def frag(seq, size, off, no, count, channel=b"", data=b""):
    return struct.pack(">IIIIHH", lcmwire.MAGIC_FRAG, seq, size, off, no, count) + \
        (channel + b"\0" if channel else b"") + data


def fragmented(rng, seq):
    """A valid fragmentation of a random message, then random edits."""
    ch = bytes(rng.choice(b"ABCDEFGHIJKLMNOPQRSTUVWXYZ_") for _ in range(rng.randint(1, 63)))
    size = rng.randint(1, MAX + 10)
    data = bytes(rng.getrandbits(8) for _ in range(size))
    fp = len(ch) + 1 + rng.randint(0, 1500)
    total = len(ch) + 1 + size
    nf = -(-total // fp)
    out, off = [], 0
    for k in range(nf):
        if k == 0:
            body = data[:fp - len(ch) - 1]
            out.append(frag(seq, size, 0, 0, nf, ch, body))
        else:
            body = data[off:off + fp]
            out.append(frag(seq, size, off, k, nf, b"", body))
        off += len(body)
    for _ in range(rng.randint(0, 4)):
        kind = rng.randrange(5)
        i = rng.randrange(len(out))
        if kind == 0:
            j = rng.randrange(len(out))
            out[i], out[j] = out[j], out[i]
        elif kind == 1:
            out.insert(rng.randrange(len(out) + 1), out[i])
        elif kind == 2 and len(out) > 1:
            del out[i]
        elif kind == 3:
            d = bytearray(out[i])
            field = rng.randrange(6)
            v = rng.choice([0, 1, 0xFFFFFFFF, 0xFFFFFF00, rng.getrandbits(32), size, size + 1])
            if len(d) < 20:
                continue
            if field < 4:
                struct.pack_into(">I", d, 4 + 4 * field, v)
            else:
                struct.pack_into(">H", d, 16 + 2 * (field - 4), v & 0xFFFF)
            out[i] = bytes(d)
        elif kind == 4:
            out[i] = out[i][:rng.randrange(len(out[i]) + 1)]
    return out


def shorts(rng):
    ch = bytes(rng.choice(b"AB\0CD") for _ in range(rng.randint(0, 70)))
    d = struct.pack(">II", lcmwire.MAGIC_SHORT, rng.getrandbits(32)) + ch
    if rng.random() < 0.7:
        d += b"\0" + bytes(rng.getrandbits(8) for _ in range(rng.randint(0, MAX + 10)))
    return [d]


def garbage(rng):
    n = rng.randint(0, 40)
    head = rng.choice([b"", b"LC02", b"LC03", struct.pack(">I", lcmwire.MAGIC_FRAG)])
    return [head + bytes(rng.getrandbits(8) for _ in range(n))]


ATTACKS = [frag(1, 1000, 0, 0, 2, b"CONTACTD_COMMAND", bytes(100)), frag(1, 1000, 0xFFFFFF00, 1, 2, b"", bytes(300)),
           struct.pack(">II", lcmwire.MAGIC_SHORT, 5) + b"CONTACTD_STATUS"]


def sequence(rng):
    """Records: ('D', port, bytes) and ('X', max_age)."""
    recs = []
    streams = []
    for s in range(rng.randint(1, 12)):
        port = 1000 + s
        kind = rng.random()
        dg = fragmented(rng, rng.getrandbits(32)) if kind < 0.6 else shorts(rng) if kind < 0.8 else garbage(rng)
        streams.append([(port, d) for d in dg])
    if rng.random() < 0.2:
        streams.append([(999, d) for d in ATTACKS])
    # Interleave the senders' datagrams, each keeping its own order.
    while any(streams):
        s = rng.choice([x for x in streams if x])
        recs.append(("D",) + s.pop(0))
        if rng.random() < 0.02:
            recs.append(("X", rng.choice([0, 5, 50, 1000000])))
    return recs


def python_side(seqs):
    lines = []
    for recs in seqs:
        r = lcmwire.Reassembler(MAX)
        t = 0
        for rec in recs:
            if rec[0] == "X":
                r.expire(t, rec[1])
                continue
            t += 1
            m = r.feed(rec[2], ("127.0.0.1", rec[1]), t, lambda ch: not ch.startswith("Z"))
            if m is not None:
                lines.append("M %d %s %d %s" % (rec[1], m[0].encode("latin-1").hex(), len(m[1]), m[1].hex()))
        lines.append("S %d %d " % (r.stats["datagrams"], r.stats["messages"]) +
                     " ".join(str(r.stats[d]) for d in lcmwire.DROPS))
    return lines


def c_side(feed, seqs):
    blob = bytearray()
    for i, recs in enumerate(seqs):
        if i:
            blob += b"R"
        for rec in recs:
            if rec[0] == "X":
                blob += b"X" + struct.pack(">I", rec[1])
            else:
                blob += b"D" + struct.pack(">HI", rec[1], len(rec[2])) + rec[2]
    out = subprocess.run([feed, str(MAX), "Z"], input=bytes(blob), capture_output=True, check=True)
    return out.stdout.decode().splitlines()


def compare(feed):
    rng = random.Random(20261221)
    seqs = [sequence(rng) for _ in range(600)]
    seqs.append([("D", 1, d) for d in ATTACKS])
    py, c = python_side(seqs), c_side(feed, seqs)
    ndg = sum(1 for s in seqs for r in s if r[0] == "D")
    nmsg = sum(1 for line in py if line.startswith("M"))
    first = next((i for i, (a, b) in enumerate(zip(py, c)) if a != b), None)
    check(py == c, "C and Python agree on %d sequences, %d datagrams: %d messages handed on, every counter equal%s"
          % (len(seqs), ndg, nmsg, "" if first is None else
             " (first difference at line %d: C %r, Python %r)" % (first, c[first][:120], py[first][:120])))
    tot = [0] * (2 + len(lcmwire.DROPS))
    for line in py:
        if line.startswith("S"):
            tot = [a + int(b) for a, b in zip(tot, line.split()[1:])]
    # The test means something only if every path was taken.
    drops = dict(zip(lcmwire.DROPS, tot[2:]))
    check(all(v > 0 for v in drops.values()), "every drop reason reached: %s" % drops)
    last = dict(zip(lcmwire.DROPS, map(int, py[-1].split()[3:])))
    check(last["frag_bounds"] == 1 and last["channel"] == 1 and py[-2].startswith("S"),
          "the two crafted datagrams alone: one fragment out of bounds, one channel without its NUL, no message")


def sockets():
    import lcm
    url = "udpm://239.255.76.67:7667?ttl=0"
    rx = lcmwire.Receiver(url, max_msg=300000)
    got = []
    rx.subscribe("CONTACTD_X", lambda ch, d: got.append(d))
    lc = lcm.LCM(url)
    theirs = []
    lc.subscribe("CONTACTD_Y", lambda ch, d: theirs.append(bytes(d)))
    sizes = [0, 1, 100, 65499 - 11, 65499 - 10, 200000]
    sent = [bytes((i * 13 + n) % 251 for i in range(n)) for n in sizes]
    for d in sent:
        lc.publish("CONTACTD_X", d)
        end = time.monotonic() + 2
        while len(got) < len(sent[:sent.index(d) + 1]) and time.monotonic() < end:
            rx.handle_timeout(10)
    check(got == sent, "liblcm publishes, lcmwire receives: %d of %d messages (%s bytes) equal" %
          (sum(a == b for a, b in zip(got, sent)), len(sent), sizes))
    tx = lcmwire.Sender(url)
    for d in sent:
        tx.publish("CONTACTD_Y", d)
        end = time.monotonic() + 2
        while len(theirs) < sent.index(d) + 1 and time.monotonic() < end:
            lc.handle_timeout(10)
    check(theirs == sent, "lcmwire publishes, liblcm receives the same bytes (%d of %d)" %
          (sum(a == b for a, b in zip(theirs, sent)), len(sent)))
    # The crafted datagrams straight at the port: counted, the receiver goes on.
    raw = __import__("socket").socket(2, 2)
    for d in ATTACKS:
        raw.sendto(d, ("239.255.76.67", 7667))
    for _ in range(20):
        rx.handle_timeout(10)
    tx.publish("CONTACTD_X", b"after")
    end = time.monotonic() + 2
    while got[-1] != b"after" and time.monotonic() < end:
        rx.handle_timeout(10)
    check(got[-1] == b"after" and rx.stats["frag_bounds"] == 1 and rx.stats["channel"] == 1,
          "the crafted datagrams are counted (out of bounds %d, channel %d) and the receiver goes on" %
          (rx.stats["frag_bounds"], rx.stats["channel"]))
    try:
        lcmwire.Receiver("memq://")
        check(False, "a memq:// URL is refused")
    except ValueError as e:
        check("receive only UDP multicast" in str(e), "a memq:// URL is refused (%s)" % e)


def signatures(path, seed_path):
    import ctypes
    lib = lcmwire._libsodium()
    seed = lcmwire.read_key_file(seed_path, "the seed", 32, secret=True)
    pk, sk = ctypes.create_string_buffer(32), ctypes.create_string_buffer(64)
    lib.crypto_sign_seed_keypair(pk, sk, seed)
    pub = os.path.join(os.path.dirname(path), "seed.pub")
    with open(pub, "w") as f:
        f.write(pk.raw.hex() + "\n")
    v = lcmwire.Verifier(pub)
    rng = random.Random(5)
    lines = [ln.split() for ln in open(path)]
    ok = flips = other = same = 0
    for ch, hexs in lines:
        d = bytes.fromhex(hexs)
        ok += v.verify(ch, d) == "ok"
        other += v.verify(ch + "X", d) == "bad"
        bad = bytearray(d)
        bad[rng.randrange(len(bad))] ^= 1 << rng.randrange(8)
        flips += v.verify(ch, bytes(bad)) != "ok"
        at = len(d) - 66
        m = lcmwire.SIG_DOMAIN + ch.encode() + b"\0" + \
            __import__("hashlib").blake2b(d[:at] + b"\0\0", digest_size=32).digest()
        sig = ctypes.create_string_buffer(64)
        lib.crypto_sign_detached(sig, None, m, ctypes.c_ulonglong(len(m)), sk)
        same += sig.raw == d[at + 2:]
    n = len(lines)
    check(ok == n, f"C-signed messages verify in Python ({ok} of {n})")
    check(flips == n and other == n, f"with a bit flipped ({flips} of {n}) or on another channel ({other} of {n}): refused")
    check(same == n, f"Python's construction of the signed bytes gives C's signatures ({same} of {n})")


def main():
    compare(sys.argv[1])
    sockets()
    signatures(sys.argv[2], sys.argv[3])
    if FAILS:
        print("%d check(s) failed" % len(FAILS))
        sys.exit(1)


if __name__ == "__main__":
    main()

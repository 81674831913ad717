#!/usr/bin/env python3
"""wire/lcmlog.py (over wire/lcmlog_index.c) against the `lcm` package's
own reader and writer, and on damaged logs.

1. Sound logs written by lcm.EventLog (random channels of 1..63 bytes,
   data of 0..70 000 bytes, event numbers and timestamps as given): both
   lcmlog.events and lcmlog.Log give every record as lcm.EventLog reads it
   back (event number, timestamp, channel, data), and nothing is counted as
   damage.
2. The crafted cases of tests/unit/tools/crafted_logs.py, after the same
   seven sound records: events() yields those seven and ends with one line
   naming the file, the offset where the damage is and what was found
   there; a file cut short is kept with truncated_ok (`truncated` is that
   offset); Log keeps the seven and names the offset in problems().
3. Damage in the middle: Log skips it to the next sync word and keeps the
   records after it (counted as one damaged region of the right size);
   events() stops at it.
4. Files that are not logs: empty, garbage, a FIFO (at once, not waiting
   for a writer), a directory, a missing file, a file above max_bytes: one
   LogError naming the file.
"""
import os
import random
import sys
import tempfile
import threading

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
sys.path.insert(0, os.path.join(REPO, "wire"))
sys.path.insert(0, os.path.join(REPO, "tests", "unit", "tools"))
import lcm  # noqa: E402
import lcmlog  # noqa: E402
import crafted_logs  # noqa: E402

FAILS = []
NCHECKS = [0]


def check(cond, what):
    NCHECKS[0] += 1
    if not cond:
        FAILS.append(what)
        print("FAIL:", what, flush=True)


def strict(path, **kw):
    """(records, error or None, the iterator) of lcmlog.events."""
    out, err, it = [], None, None
    try:
        it = lcmlog.events(path, **kw)
        for ev in it:
            out.append((ev.eventnum, ev.timestamp, ev.channel, ev.data, ev.offset))
    except lcmlog.LogError as e:
        err = str(e)
    return out, err, it


def indexed(lg):
    return [(lg.eventnum(i), int(lg.ts[i]), lg.channels[lg.chan[i]], bytes(lg.data(i)), lg.record_offset(i))
            for i in range(len(lg))]


def sound_logs(d, rng):
    for k in range(6):
        path = os.path.join(d, f"sound{k}.lcm")
        w = lcm.EventLog(path, "w", overwrite=True)
        chans = ["".join(rng.choice("ABCXYZ_019") for _ in range(rng.randint(1, 63))) for _ in range(rng.randint(1, 9))]
        n = rng.randint(1, 400)
        for i in range(n):
            size = rng.choice([0, 1, 7, 8, 9, rng.randint(0, 300), rng.randint(0, 70000)])
            data = bytes(rng.getrandbits(8) for _ in range(size)) if size < 400 else os.urandom(size)
            w.write_event(rng.randint(0, 1 << 50), rng.choice(chans), data)
        w.close()
        ref = [(ev.eventnum, ev.timestamp, ev.channel, bytes(ev.data)) for ev in lcm.EventLog(path, "r")]
        got, err, _ = strict(path)
        check(err is None, f"{path}: events() on a sound log: {err}")
        check([g[:4] for g in got] == ref, f"{path}: events() equals lcm.EventLog ({len(got)} vs {len(ref)} records)")
        lg = lcmlog.Log(path)
        check(indexed(lg) == got, f"{path}: Log equals events()")
        check(lg.damaged == 0 and lg.truncated_at < 0 and lg.problems() == "",
              f"{path}: nothing counted as damage ({lg.problems()!r})")
        check(got[0][4] == 0 and all(got[i + 1][4] == got[i][4] + 28 + len(got[i][2]) + len(got[i][3])
                                     for i in range(len(got) - 1)), f"{path}: record offsets")
        lg.close()


def crafted(d):
    good = crafted_logs.good()
    ngood = 7
    cases = crafted_logs.cases()
    expect = {    # what events() must say at the offset of the damage
        "channel_len_negative": "channel length 1..255, got -5",
        "channel_len_huge": "channel length 1..255, got 2147483647",
        "data_len_huge": "at most 67108864 data bytes in a record, got 2147483647",
        "data_len_negative": "at most 67108864 data bytes in a record, got -1",
        "bad_sync": "sync word 0xEDA1DA01, got 0x12345678",
    }
    for name in list(expect) + ["truncated_header", "truncated_data"]:
        path = os.path.join(d, name + ".lcm")
        with open(path, "wb") as f:
            f.write(cases[name][0])
        got, err, _ = strict(path)
        check(len(got) == ngood, f"{name}: events() yields the {ngood} sound records first ({len(got)})")
        where = f"{path}: offset {len(good)}: "
        check(err is not None and err.startswith(where) and "\n" not in err,
              f"{name}: events() ends with one line naming the file and offset {len(good)} ({err!r})")
        if name in expect:
            check(err is not None and expect[name] in err, f"{name}: says what it found ({err!r})")
        else:
            got2, err2, it = strict(path, truncated_ok=True)
            check(err2 is None and len(got2) == ngood and it.truncated == len(good),
                  f"{name}: truncated_ok keeps the {ngood} records and says where it ends ({err2!r}, "
                  f"{it.truncated if it else None})")
        lg = lcmlog.Log(path)
        check(len(lg) == ngood and f"byte {len(good)}" in lg.problems(),
              f"{name}: Log keeps the {ngood} records and names byte {len(good)} ({len(lg)}, {lg.problems()!r})")
        lg.close()


def middle(d, rng):
    path = os.path.join(d, "middle.lcm")
    w = lcm.EventLog(path, "w", overwrite=True)
    for i in range(10):
        w.write_event(1000 + i, "A", bytes([i]) * 20)
    w.close()
    with open(path, "rb") as f:
        raw = f.read()
    rec = 28 + 1 + 20
    junk = bytes(rng.choice(range(0, 0xED)) for _ in range(333))     # no 0xED byte: no sync word in it
    bad = raw[:4 * rec] + junk + raw[4 * rec:]
    with open(path, "wb") as f:
        f.write(bad)
    lg = lcmlog.Log(path)
    check(len(lg) == 10 and lg.damaged == 1 and lg.skipped_bytes == 333 and lg.first_damage == 4 * rec,
          f"damage in the middle: skipped to the next record ({len(lg)} records, {lg.damaged} regions, "
          f"{lg.skipped_bytes} bytes from {lg.first_damage})")
    check([bytes(lg.data(i)) for i in range(len(lg))] == [bytes([i]) * 20 for i in range(10)],
          "damage in the middle: the records after it intact")
    lg.close()
    got, err, _ = strict(path)
    check(len(got) == 4 and err is not None and f"offset {4 * rec}:" in err,
          f"damage in the middle: events() stops there ({len(got)}, {err!r})")


def not_logs(d):
    empty = os.path.join(d, "empty.lcm")
    open(empty, "wb").close()
    garbage = os.path.join(d, "garbage.lcm")
    with open(garbage, "wb") as f:
        f.write(bytes(range(256)) * 4)
    fifo = os.path.join(d, "fifo.lcm")
    os.mkfifo(fifo)
    directory = os.path.join(d, "dir.lcm")
    os.mkdir(directory)
    missing = os.path.join(d, "missing.lcm")
    big = os.path.join(d, "big.lcm")
    lcmlog.write(big, [("A", b"x" * 100)] * 3)
    for path, kw, what in [(empty, {}, "empty"), (garbage, {}, "not an LCM log"), (fifo, {}, "a FIFO"),
                           (directory, {}, "a directory"), (missing, {}, "cannot open"),
                           (big, {"max_bytes": 200}, "at most 200 bytes")]:
        for reader in (lambda: lcmlog.Log(path, **kw), lambda: list(lcmlog.events(path, **kw))):
            res = {}

            def run():
                try:
                    reader()
                    res["err"] = None
                except lcmlog.LogError as e:
                    res["err"] = str(e)
            t = threading.Thread(target=run, daemon=True)
            t.start()
            t.join(20)
            err = res.get("err", "hung")
            check(err not in (None, "hung") and err.startswith(path + ":") and what in err and "\n" not in err,
                  f"{os.path.basename(path)}: one LogError naming the file and '{what}' ({err!r})")
    lg = lcmlog.Log(big)
    check(len(lg) == 3, "the same file below max_bytes is read")
    lg.close()


def main():
    rng = random.Random(26)
    with tempfile.TemporaryDirectory(prefix="cdt-lcmlog-") as d:
        sound_logs(d, rng)
        crafted(d)
        middle(d, rng)
        not_logs(d)
    print(f"lcmlog: {NCHECKS[0] - len(FAILS)} passed, {len(FAILS)} failed")
    sys.exit(1 if FAILS else 0)


if __name__ == "__main__":
    main()

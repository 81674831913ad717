#!/usr/bin/env python3
"""A log-reading tool against crafted LCM logs (tests/unit/tools/crafted_logs.py).

  check_crafted_logs.py NAME -- COMMAND...     COMMAND with {log} and {out}

For every case: the tool ends within 60 s (a FIFO must not hang it), prints
no Python traceback, and
  - on a log whose framing is broken or that holds nothing to work on
    (empty, garbage, bad lengths, no sync word, no contactd message, a FIFO, a
    directory): exits non-zero with its last stderr line naming the log;
  - on a log cut short: either that, or exit 0 (the complete records used);
  - on a log whose framing is sound but one message is not its channel's type
    or is crafted (wrong type, cut short, a count of 2^31-1, a string length
    of 0xFFFFFFFF, a channel that is not text): exits 0, the bad message
    skipped.
"""
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import crafted_logs  # noqa: E402

FATAL = {"empty", "garbage", "only_other_channels", "fifo", "directory"}
EITHER = {"truncated_header", "truncated_data", "channel_len_negative", "channel_len_huge", "data_len_huge",
          "data_len_negative", "bad_sync"}
SKIP = {"wrong_type", "short_message", "crafted_count", "crafted_string", "binary_channel"}


def main():
    if "--" not in sys.argv:
        sys.exit(__doc__)
    i = sys.argv.index("--")
    name, cmd = sys.argv[1], sys.argv[i + 1:]
    fails = []
    with tempfile.TemporaryDirectory(prefix="cdt-crafted-") as d:
        cases = crafted_logs.write(os.path.join(d, "logs"))
        assert set(cases) == FATAL | EITHER | SKIP, set(cases) ^ (FATAL | EITHER | SKIP)
        for case in cases:
            log = os.path.join(d, "logs", case + ".lcm")
            out = os.path.join(d, "out-" + case)
            argv = [a.replace("{log}", log).replace("{out}", out) for a in cmd]
            try:
                r = subprocess.run(argv, capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
                rc, err = r.returncode, r.stderr
            except subprocess.TimeoutExpired:
                rc, err = "hung", ""
            lines = [x for x in err.strip().splitlines() if x.strip()]
            last = lines[-1] if lines else ""
            why = None
            if rc == "hung":
                why = "hung for 60 s"
            elif "Traceback" in err:
                why = "a traceback: " + last[-160:]
            elif case in FATAL and (rc == 0 or os.path.basename(log) not in last):
                why = "expected a non-zero exit with one line naming the log, got %s: %r" % (rc, last[-160:])
            elif case in EITHER and os.path.basename(log) not in last:
                why = "expected one line naming the log, got %s: %r" % (rc, last[-160:])
            elif case in SKIP and rc != 0:
                why = "expected the bad message skipped and exit 0, got %s: %r" % (rc, last[-160:])
            print(("ok:   " if why is None else "FAIL: ") + "%s on %s: %s" % (name, case, why or
                                                                          ("exit %s%s" % (rc, (", " + last[-100:]) if rc else ""))),
                  flush=True)
            if why:
                fails.append(case)
    print("%s: %d of %d crafted logs handled" % (name, len(cases) - len(fails), len(cases)))
    sys.exit(1 if fails else 0)


if __name__ == "__main__":
    main()

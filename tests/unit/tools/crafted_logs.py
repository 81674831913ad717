"""Crafted LCM logs for the tools that read logs (tools/plots, tools/export,
contactd-view): each is a way a log can be damaged or forged, and a tool must
end with one line of why (or go on without the bad record), never with a
traceback, never hang.

  crafted_logs.py DIR      writes DIR/<name>.lcm for each case, prints the names

Cases (name: what):"""
import os
import stat
import struct
import sys

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
sys.path.insert(0, os.path.join(REPO, "build", "gen", "python"))
sys.path.insert(0, os.path.join(REPO, "wire"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fixtures as fx  # noqa: E402
import lcmlog  # noqa: E402

H = struct.Struct(">IqqII")


def rec(ch, data, num=0, ts=1000000, clen=None, dlen=None, sync=lcmlog.SYNC):
    ch = ch.encode() if isinstance(ch, str) else ch
    return H.pack(sync, num, ts, len(ch) if clen is None else clen & 0xFFFFFFFF,
                  len(data) if dlen is None else dlen & 0xFFFFFFFF) + ch + data


def good():
    """A few valid messages: status, residuals, contacts."""
    out = [rec("CONTACTD_STATUS", fx.status(1).encode(), 0)]
    for k in range(5):
        out.append(rec("CONTACTD_RESIDUAL", fx.residual(10 + k).encode(), 1 + k, 1000000 + 125 * k))
    out.append(rec("CONTACTD_CONTACTS", fx.contacts(12, [fx.contact("ee_ft", "panda_hand", [0.3, 0, 0.5],
                                                                       [0, 0, -20])]).encode(), 6, 1000300))
    return b"".join(out)


def cases():
    g = good()
    res = fx.residual(20).encode()
    h8 = fx.contacts(0, []).encode()[:8]
    return {
        "empty": (b"", "a file of 0 bytes"),
        "garbage": (bytes(range(256)) * 8, "not a log at all"),
        "truncated_header": (g + rec("CONTACTD_RESIDUAL", res)[:20], "ends inside a record header"),
        "truncated_data": (g + rec("CONTACTD_RESIDUAL", res)[:-100], "ends inside a record's data"),
        "channel_len_negative": (g + rec("CONTACTD_RESIDUAL", res, clen=-5), "a channel length of -5"),
        "channel_len_huge": (g + rec("CONTACTD_RESIDUAL", res, clen=0x7FFFFFFF), "a channel length of 2^31-1"),
        "data_len_huge": (g + rec("CONTACTD_RESIDUAL", res, dlen=0x7FFFFFFF), "a data length of 2^31-1"),
        "data_len_negative": (g + rec("CONTACTD_RESIDUAL", res, dlen=-1), "a data length of -1"),
        "bad_sync": (g + rec("CONTACTD_RESIDUAL", res, sync=0x12345678), "a record without its sync word"),
        "wrong_type": (g + rec("CONTACTD_RESIDUAL", fx.status(3).encode(), 7), "a status_t on the residual channel"),
        "short_message": (g + rec("CONTACTD_CONTACTS", h8 + b"\0\0\0", 7), "a contacts_t cut after its fingerprint"),
        "crafted_count": (g + rec("CONTACTD_CONTACTS", h8 + struct.pack(">qqqqbqii", 1, 2, 3, 0, 1, 0, 0, 0x7FFFFFFF), 7),
                          "ncontacts 2^31-1 with nothing behind it"),
        "crafted_string": (g + rec("CONTACTD_STATUS", fx.status(0).encode()[:8] + struct.pack(">qqbI", 1, 2, 1,
                                                                                             0xFFFFFFFF), 7),
                           "a status_t string length of 0xFFFFFFFF"),
        "binary_channel": (g + rec(b"\xff\xfe\x00bad", res, 7), "a channel name that is not text"),
        "only_other_channels": (rec("SOMETHING_ELSE", b"x" * 40) * 3, "no contactd message in it"),
    }


def write(directory):
    os.makedirs(directory, exist_ok=True)
    names = []
    for name, (data, _) in cases().items():
        with open(os.path.join(directory, name + ".lcm"), "wb") as f:
            f.write(data)
        names.append(name)
    # Not regular files: a FIFO (a tool that opens it without care waits
    # forever) and a directory.
    fifo = os.path.join(directory, "fifo.lcm")
    if not os.path.exists(fifo):
        os.mkfifo(fifo)
    os.makedirs(os.path.join(directory, "directory.lcm"), exist_ok=True)
    return names + ["fifo", "directory"]


__doc__ += "\n" + "\n".join("  %-22s %s" % (k, v[1]) for k, v in cases().items()) + \
    "\n  %-22s %s\n  %-22s %s" % ("fifo", "a FIFO given as the log", "directory", "a directory given as the log")

if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    print("\n".join(write(sys.argv[1])))

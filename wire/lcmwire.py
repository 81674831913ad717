"""LCM's UDP multicast wire for contactd's Python programs (the C side is
wire/wire.h; the two agree datagram for datagram, tests/unit/wire/).

The Python tools receive through this module instead of the `lcm` package:
that package is a binding of liblcm's C receive path (PyPI's wheel carries
its own copy), whose reassembly trusts the lengths a datagram states, so one
crafted datagram ends the process. Here nothing is copied before its length
is checked, a bad datagram is counted by reason and dropped, and by default
only datagrams that arrived on the loopback device are read at all.

  rx = Receiver(url)                    # "" or None: LCM's default URL
  rx.subscribe("CONTACTD_CONTACTS", handler)   # handler(channel, data: bytes)
  rx.handle_timeout(50)                 # ms; returns messages dispatched
  tx = Sender(url); tx.publish(channel, data)

Wire format (big-endian): a short message is "LC02", u32 sequence, the
channel and its NUL, the payload; a fragment is "LC03", u32 sequence, u32
message size, u32 offset of its bytes in the payload, u16 fragment number,
u16 fragment count, then (fragment 0 only) the channel and its NUL, then its
bytes. A message longer than 65499 bytes with its channel is sent in
fragments of 65487 bytes, the channel counted in the first.
"""
import ctypes
import hashlib
import os
import select
import socket
import struct
import time

MAGIC_SHORT = 0x4C433032
MAGIC_FRAG = 0x4C433033
SHORT_HDR = 8
FRAG_HDR = 20
CHANNEL_MAX = 63
DGRAM_MAX = 65536
SHORT_MAX = 65499
FRAGMENT_MAX = 65487
DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"
DEFAULT_MAX_MSG = 1 << 20
SLOTS = 8

# Why datagrams were dropped (the names of wire/wire.h's counters).
DROPS = ("short_header", "magic", "channel", "too_big", "frag_header", "frag_bounds", "frag_orphan",
         "frag_repeat", "frag_size", "incomplete", "unsubscribed")


class Url:
    """udpm://GROUP:PORT[?ttl=N&recv_buf_size=N&transmit_only=B]; raises
    ValueError("URL '...': expected ...")."""

    def __init__(self, url=None):
        url = url or os.environ.get("LCM_DEFAULT_URL") or DEFAULT_URL
        self.url = url

        def bad(what):
            return ValueError(f"URL '{url}': {what}")

        if not url.startswith("udpm://"):
            raise bad("expected udpm://GROUP:PORT (contactd's programs receive only UDP multicast)")
        rest = url[7:]
        if len(rest) > 255:
            raise bad("longer than 255 characters")
        host, _, query = rest.partition("?")
        group, colon, port = host.partition(":")
        self.port, self.ttl, self.recv_buf_size = 7667, 0, 0
        if colon:
            if not port.isdigit() or not 1 <= int(port) <= 65535:
                raise bad("expected a port 1..65535")
            self.port = int(port)
        try:
            packed = socket.inet_pton(socket.AF_INET, group)
        except OSError:
            packed = b""
        if len(packed) != 4 or packed[0] >> 4 != 0xE:
            raise bad("expected a multicast group 224.0.0.0..239.255.255.255")
        self.group = socket.inet_ntop(socket.AF_INET, packed)
        for opt in filter(None, query.split("&")):
            k, _, v = opt.partition("=")
            if k == "ttl":
                if not v.isdigit() or int(v) > 255:
                    raise bad("expected ttl=0..255")
                self.ttl = int(v)
            elif k == "recv_buf_size":
                if not v.isdigit() or int(v) > 1 << 30:
                    raise bad("expected recv_buf_size=0..1073741824")
                self.recv_buf_size = int(v)
            elif k != "transmit_only":
                raise bad("expected options ttl, recv_buf_size, transmit_only")


def _channel(buf, start):
    """The channel at buf[start:] (1..63 characters, NUL-terminated within
    the buffer) and the offset after its NUL, or None."""
    z = buf.find(b"\0", start, start + CHANNEL_MAX + 1)
    if z <= start:
        return None
    try:
        return buf[start:z].decode("ascii"), z + 1
    except UnicodeDecodeError:
        return buf[start:z].decode("latin-1"), z + 1


class _Partial:
    __slots__ = ("seqno", "size", "nfrag", "got", "nbytes", "last", "channel", "seen", "data", "ignore")


class Reassembler:
    """Datagrams in, whole messages out, every length checked first.
    feed() returns (channel, data) when a message is complete, else None."""

    def __init__(self, max_msg=DEFAULT_MAX_MSG):
        if not 1 <= max_msg <= 1 << 28:
            raise ValueError(f"max_msg: expected 1..{1 << 28}, got {max_msg}")
        self.max_msg = max_msg
        self.partial = {}     # (addr, port) -> _Partial
        self.stats = {"datagrams": 0, "messages": 0}
        self.stats.update({d: 0 for d in DROPS})

    def _drop(self, why):
        self.stats[why] += 1
        return None

    def bad(self):
        """Datagrams that were not valid LCM (unsubscribed ones are not counted)."""
        return sum(self.stats[d] for d in DROPS if d != "unsubscribed")

    def expire(self, now_us, max_age_us):
        for k, p in list(self.partial.items()):
            if now_us - p.last > max_age_us:
                if not p.ignore:
                    self.stats["incomplete"] += 1
                del self.partial[k]

    def _claim(self, src):
        if len(self.partial) >= SLOTS and src not in self.partial:
            k = min(self.partial, key=lambda s: self.partial[s].last)
            if not self.partial[k].ignore:
                self.stats["incomplete"] += 1
            del self.partial[k]
        p = _Partial()
        self.partial[src] = p
        return p

    def feed(self, d, src, t_us, wanted=None):
        self.stats["datagrams"] += 1
        n = len(d)
        if n < SHORT_HDR:
            return self._drop("short_header")
        magic = struct.unpack_from(">I", d, 0)[0]
        if magic == MAGIC_FRAG:
            return self._fragment(d, src, t_us, wanted)
        if magic != MAGIC_SHORT:
            return self._drop("magic")
        ch = _channel(d, SHORT_HDR)
        if ch is None:
            return self._drop("channel")
        channel, at = ch
        if wanted is not None and not wanted(channel):
            return self._drop("unsubscribed")
        if n - at > self.max_msg:
            return self._drop("too_big")
        self.stats["messages"] += 1
        return channel, bytes(d[at:])

    def _fragment(self, d, src, t_us, wanted):
        if len(d) < FRAG_HDR:
            return self._drop("short_header")
        _, seqno, size, off, no, count = struct.unpack_from(">IIIIHH", d, 0)
        at = FRAG_HDR
        if size == 0 or size > self.max_msg:
            return self._drop("too_big")
        if count == 0 or no >= count or (no == 0 and off != 0):
            return self._drop("frag_header")
        p = self.partial.get(src)
        if p is not None and (p.seqno != seqno or p.size != size or p.nfrag != count):
            if not p.ignore:
                self.stats["incomplete"] += 1
            del self.partial[src]
            p = None
        if no == 0:
            ch = _channel(d, at)
            if ch is None:
                return self._drop("channel")
            if p is not None:
                return self._drop("frag_repeat")
            p = self._claim(src)
            p.seqno, p.size, p.nfrag, p.got, p.nbytes = seqno, size, count, 0, 0
            p.channel, at = ch
            p.ignore = wanted is not None and not wanted(p.channel)
            p.seen = set()
            p.data = None if p.ignore else bytearray(size)   # holes read as zeros
            p.last = t_us
        elif p is None:
            return self._drop("frag_orphan")
        n = len(d) - at
        if off + n > p.size:
            return self._drop("frag_bounds")
        if no in p.seen:
            return self._drop("frag_repeat")
        p.seen.add(no)
        p.got += 1
        p.nbytes += n
        p.last = t_us
        if not p.ignore and n:
            p.data[off:off + n] = d[at:]
        if p.got < p.nfrag:
            return None
        del self.partial[src]
        if p.ignore:
            return self._drop("unsubscribed")
        if p.nbytes != p.size:
            return self._drop("frag_size")
        self.stats["messages"] += 1
        return p.channel, bytes(p.data)


SO_ATTACH_FILTER, SO_LOCK_FILTER, SKF_AD_IFINDEX = 26, 44, -0x1000 + 8
SCM_TIMESTAMP = 29   # = SO_TIMESTAMP on Linux


def filter_loopback(sock):
    """Attaches a classic BPF program that keeps only datagrams that arrived
    on the loopback device (the skb's interface, whatever the addresses say)
    and locks it; as wire/rx.c does."""
    lo = socket.if_nametoindex("lo")
    # struct sock_filter {u16 code; u8 jt; u8 jf; u32 k}: ld ifindex; jeq lo; ret all; ret 0
    BPF_LD_W_ABS, BPF_JEQ_K, BPF_RET_K = 0x20, 0x15, 0x06
    prog = struct.pack("=HBBI", BPF_LD_W_ABS, 0, 0, SKF_AD_IFINDEX & 0xFFFFFFFF) + \
        struct.pack("=HBBI", BPF_JEQ_K, 0, 1, lo) + \
        struct.pack("=HBBI", BPF_RET_K, 0, 0, 0xFFFFFFFF) + \
        struct.pack("=HBBI", BPF_RET_K, 0, 0, 0)
    buf = ctypes.create_string_buffer(prog, len(prog))
    fprog = struct.pack("HP", 4, ctypes.addressof(buf))   # struct sock_fprog, native alignment
    sock.setsockopt(socket.SOL_SOCKET, SO_ATTACH_FILTER, fprog)
    sock.setsockopt(socket.SOL_SOCKET, SO_LOCK_FILTER, 1)


class Receiver:
    """A socket on the group (shared with every other subscriber, as LCM's)
    and the channels listened to. handler(channel, data) per whole message."""

    def __init__(self, url=None, local_only=True, max_msg=DEFAULT_MAX_MSG, recv_buf_size=0, batch=256):
        self.url = Url(url)
        self.reasm = Reassembler(max_msg)
        self.handlers = {}
        self.batch = batch
        self.last_expire = 0
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            if local_only:
                filter_loopback(s)   # before bind: nothing from elsewhere ever queues
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            rb = recv_buf_size or self.url.recv_buf_size or 2 << 20
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rb)
            s.setsockopt(socket.SOL_SOCKET, SCM_TIMESTAMP, 1)
            s.bind(("0.0.0.0", self.url.port))
            mreq = socket.inet_aton(self.url.group) + socket.inet_aton("0.0.0.0")
            s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
            s.setblocking(False)
        except OSError as e:
            s.close()
            raise OSError(e.errno, f"{self.url.url}: cannot listen on the group ({e.strerror}; "
                                   "is there a multicast route? docs/lcm.md)") from None
        self.sock = s

    @property
    def stats(self):
        return self.reasm.stats

    def bad(self):
        return self.reasm.bad()

    def subscribe(self, channel, handler):
        if not 1 <= len(channel.encode()) <= CHANNEL_MAX:
            raise ValueError(f"channel '{channel}': expected 1..{CHANNEL_MAX} characters")
        self.handlers.setdefault(channel, []).append(handler)

    def fileno(self):
        return self.sock.fileno()

    def close(self):
        self.sock.close()

    def handle(self):
        """Reads what is pending (at most `batch` datagrams) and dispatches;
        returns the messages dispatched."""
        done = 0
        wanted = self.handlers.__contains__
        for _ in range(self.batch):
            try:
                d, anc, flags, src = self.sock.recvmsg(DGRAM_MAX, socket.CMSG_SPACE(16))
            except (BlockingIOError, InterruptedError):
                break
            t = 0
            for level, kind, val in anc:
                if level == socket.SOL_SOCKET and kind == SCM_TIMESTAMP and len(val) >= 16:
                    sec, usec = struct.unpack_from("=qq", val)
                    t = sec * 1000000 + usec
            t = t or time.time_ns() // 1000
            if flags & socket.MSG_TRUNC:
                d = b""
            m = self.reasm.feed(d, src, t, wanted)
            if m is not None:
                for h in self.handlers.get(m[0], ()):
                    h(m[0], m[1])
                done += 1
        now = time.time_ns() // 1000
        if now - self.last_expire > 100000:
            self.reasm.expire(now, 1000000)
            self.last_expire = now
        return done

    def handle_timeout(self, timeout_ms):
        """Waits up to timeout_ms for a datagram, then handle(); 0 on timeout."""
        try:
            r, _, _ = select.select([self.sock], [], [], max(0.0, timeout_ms) / 1000.0)
        except InterruptedError:
            return 0
        return self.handle() if r else 0


class Sender:
    """Publishes on the group as liblcm does (short messages and fragments)."""

    def __init__(self, url=None):
        self.url = Url(url)
        self.seq = 0
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, self.url.ttl)
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
        self.sock = s
        self.dest = (self.url.group, self.url.port)

    def close(self):
        self.sock.close()

    def datagrams(self, channel, data):
        """The datagrams that carry one message (what publish sends)."""
        ch = channel.encode()
        if not 1 <= len(ch) <= CHANNEL_MAX:
            raise ValueError(f"channel '{channel}': expected 1..{CHANNEL_MAX} characters")
        data = bytes(data)
        seq = self.seq & 0xFFFFFFFF
        self.seq += 1
        if len(ch) + 1 + len(data) <= SHORT_MAX:
            return [struct.pack(">II", MAGIC_SHORT, seq) + ch + b"\0" + data]
        total = len(ch) + 1 + len(data)
        nfrag = -(-total // FRAGMENT_MAX)
        if nfrag > 65535:
            raise ValueError(f"message of {len(data)} bytes: too long for LCM")
        first = FRAGMENT_MAX - len(ch) - 1
        out = [struct.pack(">IIIIHH", MAGIC_FRAG, seq, len(data), 0, 0, nfrag) + ch + b"\0" + data[:first]]
        off = first
        for no in range(1, nfrag):
            out.append(struct.pack(">IIIIHH", MAGIC_FRAG, seq, len(data), off, no, nfrag) +
                       data[off:off + FRAGMENT_MAX])
            off += FRAGMENT_MAX
        return out

    def publish(self, channel, data):
        for d in self.datagrams(channel, data):
            self.sock.sendto(d, self.dest)


# ---- signatures on contactd's outputs (wire/sign.h) ----------------------

SIG_BYTES = 64
SIG_DOMAIN = b"contactd-out-v1\0"
_sodium = None


def _libsodium():
    """libsodium through ctypes (the library the daemon signs with)."""
    global _sodium
    if _sodium is None:
        import ctypes.util
        name = ctypes.util.find_library("sodium") or "libsodium.so.23"
        try:
            lib = ctypes.CDLL(name)
        except OSError as e:
            raise OSError(f"libsodium ({name}) cannot be loaded: {e}; scripts/install-deps.sh installs it") from None
        if lib.sodium_init() < 0:
            raise OSError("libsodium does not start")
        lib.crypto_sign_verify_detached.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_ulonglong,
                                                    ctypes.c_char_p]
        _sodium = lib
    return _sodium


def read_regular(path, what, cap):
    """The bytes of a regular file of at most cap bytes (a FIFO or a device
    is refused before anything is read, and never blocks). Raises ValueError
    or OSError naming the file and what it was for."""
    import stat
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as e:
        raise OSError(e.errno, f"{path}: cannot open {what}: {e.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = "a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode) else \
                "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "not a regular file"
            raise ValueError(f"{path}: expected a regular file for {what}, got {kind}")
        if st.st_size > cap:
            raise ValueError(f"{path}: {what} is {st.st_size} bytes, above its cap of {cap}")
        os.set_blocking(fd, True)
        chunks = []
        while True:
            b = os.read(fd, 1 << 16)
            if not b:
                break
            chunks.append(b)
            if sum(map(len, chunks)) > cap:
                raise ValueError(f"{path}: {what} grew above its cap of {cap} while it was read")
        return b"".join(chunks)
    finally:
        os.close(fd)


CAP_CONFIG = 4 << 20


def load_config(path):
    """A contactd configuration (YAML) as the tools read it: a regular file
    of at most 4 MiB, parsed safely. Raises ValueError/OSError naming it."""
    import yaml
    text = read_regular(path, "the configuration", CAP_CONFIG)
    try:
        doc = yaml.safe_load(text.decode("utf-8", "replace"))
    except yaml.YAMLError as e:
        raise ValueError(f"{path}: not YAML: {str(e).splitlines()[0]}") from None
    if doc is not None and not isinstance(doc, dict):
        raise ValueError(f"{path}: expected a YAML mapping at the top")
    return doc or {}


def read_key_file(path, what, nbytes, secret=False, max_bytes=None):
    """A key file of hexadecimal text (white space ignored), nbytes long (or
    nbytes..max_bytes); only a regular file of at most 4 KiB is read. Raises
    ValueError or OSError naming the file."""
    import stat
    hi = max_bytes or nbytes
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC | os.O_NOFOLLOW)
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(f"{path}: expected a regular file for {what}")
        if st.st_size > 4096:
            raise ValueError(f"{path}: expected {what} of at most 4096 bytes, the file has {st.st_size}")
        if secret and st.st_mode & (stat.S_IRWXG | stat.S_IRWXO):
            raise ValueError(f"{path}: {what} is readable by group or others (mode {stat.S_IMODE(st.st_mode):04o}); "
                             "chmod 600 it")
        text = "".join(os.read(fd, 4096).decode("ascii", "replace").split())
    finally:
        os.close(fd)
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if not nbytes <= len(key) <= hi:
        want = f"{2 * nbytes}" if hi == nbytes else f"{2 * nbytes}..{2 * hi}"
        raise ValueError(f"{path}: expected {want} hexadecimal digits for {what}, got {len(text)} characters")
    return key


class Verifier:
    """Checks contactd's signature on a whole message, with its public key
    (a file: lcm.public_key). verify() -> "ok", "unsigned" or "bad"."""

    def __init__(self, path):
        self.pk = read_key_file(path, "contactd's public key", 32)
        self.lib = _libsodium()

    def verify(self, channel, data):
        data = bytes(data)
        if len(data) < 2 + SIG_BYTES:
            return "unsigned"
        at = len(data) - 2 - SIG_BYTES
        if data[at:at + 2] != b"\x00\x40":
            return "unsigned" if data[-2:] == b"\x00\x00" else "bad"
        ch = channel.encode("latin-1")
        if len(ch) > 255:
            return "bad"
        digest = hashlib.blake2b(data[:at] + b"\x00\x00", digest_size=32).digest()
        m = SIG_DOMAIN + ch + b"\0" + digest
        ok = self.lib.crypto_sign_verify_detached(data[at + 2:], m, len(m), self.pk) == 0
        return "ok" if ok else "bad"


SIG_NAMES = {"ok": "signed by contactd", "unsigned": "not signed", "bad": "signature not contactd's"}


class Fresh:
    """Freshness of contactd's messages as wire/sign.h's cdw_fresh: utime
    within max_skew_us of this host's clock, and (take) seq above the last
    taken from the same daemon instance. Returns None or why not."""

    def __init__(self, max_skew_us):
        self.max_skew_us = max_skew_us
        self.instance, self.seq = None, None

    def time(self, utime, now_us=None):
        now_us = time.time_ns() // 1000 if now_us is None else now_us
        if utime < now_us - self.max_skew_us:
            return "too old"
        if utime > now_us + self.max_skew_us:
            return "from the future"
        return None

    def take(self, instance, seq, utime, now_us=None):
        why = self.time(utime, now_us)
        if why:
            return why
        if self.instance == instance and seq <= self.seq:
            return "replayed (seq not above the last)"
        self.instance, self.seq = instance, seq
        return None

#!/usr/bin/env python3
"""contactd-view: the robot, its contacts and its residuals in a web browser.

  contactd-view LOG.lcm            a recorded log, with a time slider and playback
  contactd-view --live             what the daemon publishes now (LCM)

Options: --config FILE (URL, channels, URDF and sensors; default
$CONTACTD_CONFIG, else config/rig.yaml), --url URL, --port N (0: any free
port; default 8077), --host ADDR (default 127.0.0.1: only this machine),
--rate HZ (live batches sent to the browser, default 30), --open (start
this machine's web browser on the page), --package-path
DIR[:DIR] (where package:// meshes of the URDF are looked for; default
$ROS_PACKAGE_PATH).

It prints the address to open, then serves until interrupted. Everything the
page loads comes from this server: the page, three.js, urdf-loader and uPlot
(installed by scripts/install-deps.sh into build/view/node_modules), the URDF
and its meshes. Live, it is an ordinary LCM subscriber: it keeps the newest
residual and contacts message and decodes at most 100 per second of each, so
8 kHz residuals cost it little and the daemon nothing.
"""
import argparse
import json
import mimetypes
import os
import signal
import sys
import threading
import time
import urllib.parse
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import frames as fr  # noqa: E402
import rigmodel  # noqa: E402

REPO = fr.REPO
WEB = os.path.join(HERE, "web")
VENDOR_PACKAGES = ("three", "urdf-loader", "uplot")
mimetypes.add_type("text/javascript", ".js")
mimetypes.add_type("text/javascript", ".mjs")
mimetypes.add_type("model/stl", ".stl")
mimetypes.add_type("model/vnd.collada+xml", ".dae")


def die(msg, code=1):
    print(f"contactd-view: {msg}", file=sys.stderr)
    sys.exit(code)


def default_config():
    for c in (os.environ.get("CONTACTD_CONFIG"), os.path.join(REPO, "config", "rig.yaml")):
        if c and os.path.exists(c):
            return c
    return None


def vendor_root():
    """node_modules holding the page's libraries (build/view, or $CONTACTD_VIEW_VENDOR)."""
    return os.environ.get("CONTACTD_VIEW_VENDOR") or os.path.join(REPO, "build", "view", "node_modules")


class MeshResolver:
    """package://PKG/REL (and plain relative paths) of the URDF's meshes,
    looked for under the package path and beside the URDF; only meshes that
    exist are offered to the page, so a URDF whose meshes are not shipped
    shows its collision shapes without a single failed request."""

    def __init__(self, urdf, package_path):
        self.urdf_dir = os.path.dirname(os.path.abspath(urdf))
        self.dirs = [d for d in (package_path or "").split(":") if d]

    def find(self, name):
        if name.startswith("package://"):
            rel = name[len("package://"):]
            for d in self.dirs:
                p = os.path.join(d, rel)
                if os.path.isfile(p):
                    return p
            return None
        if name.startswith("file://"):
            name = name[len("file://"):]
        p = name if os.path.isabs(name) else os.path.join(self.urdf_dir, name)
        return p if os.path.isfile(p) else None


class Live:
    """The LCM subscriber. Its handlers only keep bytes; decoding happens at
    most 100 times per second per kind, in the thread that sends frames."""

    KEEP_S = 0.01

    def __init__(self, url, channels, segments, local_only=True):
        # contactd's own receiver (wire/lcmwire.py): every length checked,
        # loopback only by default; the lcm package's C receive path is not used.
        sys.path.insert(0, os.path.join(REPO, "wire"))
        import lcmwire
        try:
            self.lc = lcmwire.Receiver(url or None, local_only=local_only)
        except ValueError as e:     # the URL
            raise OSError(str(e)) from None
        self.channels, self.segments = channels, segments
        self.lock = threading.Lock()
        self.received = {"residual": 0, "contacts": 0, "status": 0}
        self.bad = 0    # datagrams on our channels that are not valid messages
        self.pending_res, self.pending_con = [], []
        self.status_raw = None
        self.last_keep = {"residual": 0.0, "contacts": 0.0}
        self.last_con_len = -1
        self.t0 = None
        self.last_utime = 0
        self.latest = {"frame": None, "contacts": None, "status": None}
        self.stop = False
        self.lc.subscribe(channels["residual"], self._on_residual)
        self.lc.subscribe(channels["contacts"], self._on_contacts)
        self.lc.subscribe(channels["status"], self._on_status)
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _on_residual(self, ch, data):
        now = time.monotonic()
        with self.lock:
            self.received["residual"] += 1
            if now - self.last_keep["residual"] >= self.KEEP_S:
                self.last_keep["residual"] = now
                self.pending_res.append(data)
            else:
                self.pending_res[-1:] = [data]    # keep the newest of the interval

    def _on_contacts(self, ch, data):
        now = time.monotonic()
        with self.lock:
            self.received["contacts"] += 1
            # A change of the contact set changes the message's length (one
            # contact more or less): such a message is kept undecoded, so an
            # onset or a release between two frames is not lost.
            changed = len(data) != self.last_con_len
            self.last_con_len = len(data)
            if changed or now - self.last_keep["contacts"] >= self.KEEP_S or not self.pending_con:
                self.last_keep["contacts"] = now
                self.pending_con.append(data)
            else:
                self.pending_con[-1] = data

    def _on_status(self, ch, data):
        with self.lock:
            self.received["status"] += 1
            self.status_raw = data

    def _run(self):
        while not self.stop:
            self.lc.handle_timeout(200)

    def take(self):
        """Decodes what arrived since the last call: (residual frames,
        contacts messages, status or None)."""
        with self.lock:
            res, con, sta = self.pending_res, self.pending_con, self.status_raw
            self.pending_res, self.pending_con, self.status_raw = [], [], None
        frames = []
        for d in res:
            r = fr.decode(fr.residual_t, d)
            if r is None:
                self.bad += 1    # not a residual_t (another type, or a crafted datagram)
                continue
            r = fr.to_dict(r)
            if self.t0 is None or r["utime"] < self.last_utime:
                self.t0 = r["utime"]     # first message, or the daemon restarted: time starts over
            self.last_utime = r["utime"]
            frames.append(fr.residual_frame(r, self.t0, self.segments))
        cons = []
        for d in con:
            m = fr.decode(fr.contacts_t, d)
            if m is None:
                self.bad += 1
                continue
            m = fr.to_dict(m)
            m["t"] = (m["utime"] - self.t0) * 1e-6 if self.t0 is not None else 0.0
            cons.append(m)
        st = None
        if sta is not None:
            st = fr.decode(fr.status_t, sta)
            if st is None:
                self.bad += 1
            else:
                st = fr.to_dict(st)
                st["t"] = (st["utime"] - self.t0) * 1e-6 if self.t0 is not None else 0.0
        with self.lock:
            if frames:
                self.latest["frame"] = frames[-1]
            if cons:
                self.latest["contacts"] = cons[-1]
            if st:
                self.latest["status"] = st
        return frames, cons, st


class Broadcaster:
    """Takes from the subscriber at the frame rate and hands each batch to
    every connected page (each has its own queue; a slow page drops batches,
    never the subscriber)."""

    def __init__(self, live, rate):
        self.live, self.period = live, 1.0 / rate
        self.lock = threading.Condition()
        self.seq, self.batch = 0, None
        self.sent = 0
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self):
        while True:
            time.sleep(self.period)
            frames, cons, st = self.live.take()
            if not (frames or cons or st):
                continue
            with self.lock:
                self.seq += 1
                self.batch = json.dumps({"frames": frames, "contacts": cons, "status": st},
                                        separators=(",", ":"))
                self.lock.notify_all()

    def wait(self, seq, timeout):
        with self.lock:
            if self.seq == seq:
                self.lock.wait(timeout)
            return self.seq, (self.batch if self.seq != seq else None)


class Handler(BaseHTTPRequestHandler):
    server_version = "contactd-view"
    app = None   # set in main()

    def log_message(self, fmt, *args):   # quiet: the page polls
        pass

    def _send(self, code, body, ctype="application/json", cache=False):
        if isinstance(body, str):
            body = body.encode()
        self.send_response(code)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "max-age=3600" if cache else "no-store")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _file(self, path, root):
        real = os.path.realpath(path)
        if not (real.startswith(os.path.realpath(root) + os.sep) and os.path.isfile(real)):
            return self._send(404, f"not found: {self.path}\n", "text/plain")
        ctype = mimetypes.guess_type(real)[0] or "application/octet-stream"
        with open(real, "rb") as fh:
            self._send(200, fh.read(), ctype, cache=True)

    def do_HEAD(self):
        self.do_GET()

    def do_GET(self):
        app = self.app
        u = urllib.parse.urlparse(self.path)
        p = urllib.parse.unquote(u.path)
        if p in ("/", "/index.html"):
            return self._file(os.path.join(WEB, "index.html"), WEB)
        if p.startswith("/static/"):
            return self._file(os.path.join(WEB, p[len("/static/"):]), WEB)
        if p.startswith("/vendor/"):
            pkg = p[len("/vendor/"):].split("/", 1)[0]
            if pkg not in VENDOR_PACKAGES:
                return self._send(404, "not a vendored package\n", "text/plain")
            return self._file(os.path.join(vendor_root(), p[len("/vendor/"):]), os.path.join(vendor_root(), pkg))
        if p == "/robot.urdf":
            with open(app["urdf"], "rb") as fh:
                return self._send(200, fh.read(), "application/xml")
        if p.startswith("/mesh/"):
            f = app["meshes"].get(p[len("/mesh/"):])
            if f is None:
                return self._send(404, "no such mesh\n", "text/plain")
            with open(f, "rb") as fh:
                return self._send(200, fh.read(), mimetypes.guess_type(f)[0] or "application/octet-stream", True)
        if p == "/api/meta":
            return self._send(200, json.dumps(app["meta"]))
        if p == "/api/log" and app["log"] is not None:
            return self._send(200, app["log_json"])
        if p == "/api/state":
            return self._send(200, json.dumps(app["state"]()))
        if p == "/api/live" and app["broadcaster"] is not None:
            return self._events()
        return self._send(404, f"not found: {self.path}\n", "text/plain")

    def _events(self):
        """Server-sent events: one JSON batch per frame period."""
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        b = self.app["broadcaster"]
        seq = b.seq
        try:
            self.wfile.write(b": contactd-view\n\n")
            self.wfile.flush()
            while True:
                seq, batch = b.wait(seq, 1.0)
                if batch is None:
                    self.wfile.write(b": idle\n\n")     # keeps the connection checked
                else:
                    self.wfile.write(b"data: " + batch.encode() + b"\n\n")
                    b.sent += 1
                self.wfile.flush()
        except (BrokenPipeError, ConnectionResetError):
            return


class Server(ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True


def mesh_table(rig, resolver):
    """{served name: file} of the visual meshes that exist, and the page's
    map from the URDF's filename to the served name."""
    served, names = {}, {}
    for s in rig.visual:
        if s.kind != "mesh" or s.mesh in names:
            continue
        f = resolver.find(s.mesh)
        if f:
            key = f"{len(served)}/{os.path.basename(f)}"
            served[key] = f
            names[s.mesh] = "/mesh/" + key
    return served, names


def main():
    ap = argparse.ArgumentParser(prog="contactd-view", description="contactd in a web browser: the robot, "
                                 "its contacts and residuals, live over LCM or from an LCM log")
    ap.add_argument("log", nargs="?", help="LCM log (lcm-logger's, or contactd --replay --lcm-log)")
    ap.add_argument("--live", action="store_true", help="subscribe to the daemon's channels")
    ap.add_argument("--config", default=None)
    ap.add_argument("--url", help="LCM URL (default: the configuration's lcm.url)")
    ap.add_argument("--urdf", help="robot model (default: the configuration's)")
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=8077)
    ap.add_argument("--rate", type=float, default=30.0, help="live: batches per second to the page")
    ap.add_argument("--log-rate", type=float, default=100.0, help="log: residual frames per second kept")
    ap.add_argument("--package-path", default=os.environ.get("ROS_PACKAGE_PATH", ""))
    ap.add_argument("--open", action="store_true", help="open the page in this machine's web browser")
    a = ap.parse_args()
    if bool(a.log) == bool(a.live):
        die("give either an LCM log or --live (see --help)", 2)
    if a.rate <= 0 or a.log_rate <= 0:
        die("--rate and --log-rate must be positive", 2)
    config = a.config or default_config()
    if a.config and not os.path.exists(a.config):
        die(f"{a.config}: no such configuration file")
    try:
        cfg, rig = rigmodel.load_rig(config, a.urdf)
    except rigmodel.ConfigError as e:
        die(str(e))
    urdf = rig.urdf
    vroot = vendor_root()
    for pkg in VENDOR_PACKAGES:
        if not os.path.isdir(os.path.join(vroot, pkg)):
            die(f"{os.path.join(vroot, pkg)} is missing: run scripts/install-deps.sh (installs the page's "
                "libraries from npm)")
    served, mesh_names = mesh_table(rig, MeshResolver(urdf, a.package_path))
    meta = {"mode": "live" if a.live else "log", "channels": cfg["channels"], "config": config, "urdf": urdf,
            "meshes": mesh_names, "flags": [[b, n] for b, n in fr.FLAGS], "states": fr.STATE_NAMES,
            "rig": rig.meta(), "joint_names": cfg["joints"], "sensor_names": [x["name"] for x in cfg["sensors"]],
            "locked": cfg["locked"]}
    app = {"urdf": urdf, "meshes": served, "meta": meta, "log": None, "broadcaster": None}
    if a.log:
        if not os.path.exists(a.log):
            die(f"{a.log}: no such file")
        try:
            log = fr.LogReader(a.log, cfg["channels"], rig.segments, a.log_rate)
        except IOError as e:
            die(str(e))
        if not log.frames:
            die(f"{a.log}: no residual_t messages on {cfg['channels']['residual']} "
                f"({log.counts['contacts']} contacts, {log.counts['status']} status messages)")
        app["log"] = log
        first = log.frames[0]
        meta["joint_names"], meta["sensor_names"] = first.pop("joint_names"), first.pop("sensor_names")
        app["log_json"] = json.dumps(log.document(), separators=(",", ":"))
        meta["log"] = {"path": os.path.abspath(a.log), "duration": log.duration, "counts": log.counts}
        app["state"] = lambda: {"mode": "log", "counts": log.counts, "frames": len(log.frames),
                                "contacts": len(log.contacts), "status": len(log.status)}
        what = f"{a.log}: {log.counts['residual']} residuals, {log.counts['contacts']} contacts, " \
               f"{log.counts['status']} status messages over {log.duration:.2f} s"
    else:
        url = a.url or cfg["url"]
        try:
            live = Live(url, cfg["channels"], rig.segments)
        except (IOError, OSError, RuntimeError) as e:
            die(f"cannot subscribe on {url}: {e}")
        app["broadcaster"] = Broadcaster(live, a.rate)
        meta["live"] = {"url": url}

        def state():
            with live.lock:
                return {"mode": "live", "url": url, "received": dict(live.received), "bad": live.bad,
                        "batches_sent": app["broadcaster"].sent, **live.latest}
        app["state"] = state
        what = f"live on {url}"
    Handler.app = app
    try:
        srv = Server((a.host, a.port), Handler)
    except OSError as e:
        die(f"cannot listen on {a.host}:{a.port}: {e.strerror}")
    host, port = srv.server_address[:2]
    if a.host not in ("127.0.0.1", "localhost", "::1"):
        print(f"contactd-view: listening on {a.host}: reachable from other machines", file=sys.stderr)
    print(f"contactd-view: {what}", flush=True)
    page = f"http://{'127.0.0.1' if host == '0.0.0.0' else host}:{port}/"
    print(f"contactd-view: open {page}", flush=True)
    if a.open:
        import webbrowser
        if not webbrowser.open(page):
            print("contactd-view: no web browser found here: open the address above in one", file=sys.stderr)
    signal.signal(signal.SIGTERM, lambda *_: threading.Thread(target=srv.shutdown).start())
    try:
        srv.serve_forever(poll_interval=0.2)
    except KeyboardInterrupt:
        pass
    srv.server_close()
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""contactd-view: the robot, its contacts and its residuals in a web browser.

  contactd-view LOG.lcm            a recorded log, with a time slider and playback
  contactd-view --live             what the daemon publishes now (LCM)

Options: --config FILE (the robot, and live the LCM URL and channels;
default $CONTACTD_CONFIG, else config/rig.yaml), --url URL, --network (take
datagrams from other machines too), --port N (0: any
free port; default 8077), --host ADDR (default 127.0.0.1: only this
machine), --rate HZ (live batches sent to the browser, default 30), --open
(start this machine's web browser on the page).

The robot is the model as contactd loads it (`contactd-model info`: the
URDF with what the configuration adds, sensors declared with `between:`
included), the LCM settings the daemon's own reading (`contactd --check
--json`); the server reads neither the YAML nor the URDF itself.

It prints the address to open, then serves until interrupted. Everything the
page loads comes from this server: the page, three.js, urdf-loader and uPlot
(installed by scripts/install-deps.sh into build/view/node_modules), the
robot's description and its meshes. Live, it receives through contactd's own
receiver (wire/lcmwire.py; loopback only unless --network or lcm.network):
it keeps the newest residual and contacts message and decodes at most 100
per second of each, so 8 kHz residuals cost it little and the daemon nothing.
"""
import argparse
import gzip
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
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "common"))
from contactd_tools import REPO, daemon_config  # noqa: E402
sys.path.insert(0, os.path.join(REPO, "wire"))     # lcmlog, lcmwire: the wire formats
import lcmlog  # noqa: E402
from contactd_tools import messages as fr  # noqa: E402
from contactd_tools import model as rigmodel  # noqa: E402
import logdoc  # noqa: E402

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


def live_frame(r, t0, model):
    """The page's frame of one decoded residual message (live): the same
    quantities as a row of logdoc's columns."""
    import numpy as np
    q = dict(zip(r["joint_names"], r["q"]))
    poses = model.poses({k: (v if v is not None else float("nan")) for k, v in q.items()})
    cols = {k: np.array([r[k]], dtype=float) for k in ("residual_base",)}
    cols["sensor_names"], cols["sensor_valid"] = r["sensor_names"], np.array([r["sensor_valid"]], dtype=bool)
    segw = {}
    for name, w in fr.segment_wrench_columns(cols, model.segments).items():
        at = poses[next(s["link"] for s in model.segments if s["name"] == name)][1]
        ws = fr.at_point(w[0], at)
        segw[name] = {"force": logdoc._list(ws[:3]), "moment": logdoc._list(ws[3:]), "at": logdoc._list(at)}
    return {"t": (r["utime"] - t0) * 1e-6, "utime": r["utime"], "tick": r["tick"], "state": r["state"],
            "q": r["q"], "joint_residual": r["joint_residual"], "joint_valid": r["joint_valid"],
            "sensor_force": [x[:3] for x in r["residual_base"]], "sensor_valid": r["sensor_valid"],
            "sensor_age_us": r["sensor_age_us"], "segment_wrench": segw}


class Live:
    """The LCM subscriber. Its handlers only keep bytes; decoding happens at
    most 100 times per second per kind, in the thread that sends frames."""

    KEEP_S = 0.01

    def __init__(self, url, channels, model, local_only=True):
        # contactd's own receiver (wire/lcmwire.py): every length checked,
        # loopback only by default; the lcm package's C receive path is not used.
        import lcmwire
        try:
            self.lc = lcmwire.Receiver(url or None, local_only=local_only)
        except ValueError as e:     # the URL
            raise OSError(str(e)) from None
        self.channels, self.model = channels, model
        self.lock = threading.Lock()
        self.received = {"residual": 0, "contacts": 0, "status": 0, "events": 0}
        self.bad = 0    # datagrams on our channels that are not valid messages
        self.pending_res, self.pending_con, self.pending_ev = [], [], []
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
        if channels.get("events"):
            self.lc.subscribe(channels["events"], self._on_event)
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

    def _on_event(self, ch, data):
        with self.lock:
            self.received["events"] += 1
            self.pending_ev.append(data)     # rare, and each one matters: every one kept

    def _run(self):
        while not self.stop:
            self.lc.handle_timeout(200)

    def take(self):
        """Decodes what arrived since the last call: (residual frames,
        contacts messages, status or None, events)."""
        with self.lock:
            res, con, sta, evs = self.pending_res, self.pending_con, self.status_raw, self.pending_ev
            self.pending_res, self.pending_con, self.status_raw, self.pending_ev = [], [], None, []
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
            frames.append(live_frame(r, self.t0, self.model))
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
        events = []
        for d in evs:
            m = fr.decode(fr.event_t, d)
            if m is None:
                self.bad += 1
                continue
            m = fr.to_dict(m)
            m["t"] = (m["utime"] - self.t0) * 1e-6 if self.t0 is not None else 0.0
            m["kind_name"] = fr.EVENT_KINDS.get(m["kind"], str(m["kind"]))
            m["flag_names"] = fr.flag_names(m["flags"])
            events.append(m)
        with self.lock:
            if frames:
                self.latest["frame"] = frames[-1]
            if cons:
                self.latest["contacts"] = cons[-1]
            if st:
                self.latest["status"] = st
        return frames, cons, st, events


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
            frames, cons, st, evs = self.live.take()
            if not (frames or cons or st or evs):
                continue
            with self.lock:
                self.seq += 1
                self.batch = json.dumps({"frames": frames, "contacts": cons, "status": st, "events": evs},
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

    def _send(self, code, body, ctype="application/json", cache=False, gzipped=None):
        """gzipped: the body already compressed (the log document, the
        meshes): sent as such to a browser that accepts gzip."""
        if isinstance(body, str):
            body = body.encode()
        if gzipped is not None and "gzip" in (self.headers.get("Accept-Encoding") or ""):
            body = gzipped
        else:
            gzipped = None
        self.send_response(code)
        self.send_header("Content-Type", ctype)
        if gzipped is not None:
            self.send_header("Content-Encoding", "gzip")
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
            return self._send(200, app["urdf_text"], "application/xml")
        if p.startswith("/mesh/"):
            f = app["meshes"].get(p[len("/mesh/"):])
            if f is None:
                return self._send(404, "no such mesh\n", "text/plain")
            body, gz = app["mesh_cache"].get(f, (None, None))
            if body is None:
                with open(f, "rb") as fh:
                    body = fh.read()
                gz = gzip.compress(body, 6)
                app["mesh_cache"][f] = (body, gz)
            return self._send(200, body, mimetypes.guess_type(f)[0] or "application/octet-stream", True, gz)
        if p == "/api/meta":
            return self._send(200, json.dumps(app["meta"]))
        if p == "/api/log" and app["log"] is not None:
            return self._send(200, app["log_json"], gzipped=app["log_gz"])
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


def mesh_table(model):
    """{served name: file} of the meshes that exist (visual and collision),
    and the URDF the page loads, whose mesh references are those served
    names: only meshes that exist are offered, so a description whose
    visual meshes are not installed shows its collision shapes without a
    single failed request."""
    served, by_file = {}, {}

    def name(f):
        if f not in by_file:
            key = f"{len(served)}/{os.path.basename(f)}"
            served[key] = f
            by_file[f] = "/mesh/" + key
        return by_file[f]
    text = model.urdf_text(mesh_uri=lambda v: name(v["file"]) if v.get("file") else None,
                           collision_uri=lambda s: name(s["file"]) if s.get("file") else None)
    return served, text


def page_meta(model):
    """What the page needs to know about the robot beside its URDF."""
    return {"root": model.root,
            "segments": [{k: s[k] for k in ("name", "joint", "link", "links", "parent", "children", "color", "tint")}
                         for s in model.segments],
            "link_colors": {ln: (model.colors[model.link_segment[ln]] if ln in model.link_segment
                                 else rigmodel.colors.NO_SEGMENT) for ln in model.links},
            "link_tints": {ln: (rigmodel.colors.tint(model.colors[model.link_segment[ln]])
                                if ln in model.link_segment else rigmodel.colors.NO_SEGMENT) for ln in model.links},
            "no_segment_color": rigmodel.colors.NO_SEGMENT,
            "visual_links": sorted(ln for ln, x in model.links.items()
                                   if any(v["kind"] != "mesh" or v.get("file") for v in x.get("visuals", [])))}


def main():
    ap = argparse.ArgumentParser(prog="contactd-view", description="contactd in a web browser: the robot, "
                                 "its contacts and residuals, live over LCM or from an LCM log")
    ap.add_argument("log", nargs="?", help="LCM log (lcm-logger's, or contactd --replay --lcm-log)")
    ap.add_argument("--live", action="store_true", help="subscribe to the daemon's channels")
    ap.add_argument("--config", default=None)
    ap.add_argument("--url", help="LCM URL (default: the configuration's lcm.url)")
    ap.add_argument("--network", action="store_true",
                    help="live: take datagrams from other machines too (default: loopback only, unless the "
                    "configuration's lcm.network)")
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=8077)
    ap.add_argument("--rate", type=float, default=30.0, help="live: batches per second to the page")
    ap.add_argument("--log-rate", type=float, default=100.0, help="log: residual frames per second kept")
    ap.add_argument("--open", action="store_true", help="open the page in this machine's web browser")
    a = ap.parse_args()
    if bool(a.log) == bool(a.live):
        die("give either an LCM log or --live (see --help)", 2)
    if a.rate <= 0 or a.log_rate <= 0:
        die("--rate and --log-rate must be positive", 2)
    config = a.config or default_config()
    try:
        model = rigmodel.load(config)
    except rigmodel.ModelError as e:
        die(str(e))
    # The daemon's channels, when the configuration is a daemon's (a
    # description alone, as in tests/published/, has none: a log's messages
    # are then known by their type, and live needs one).
    try:
        daemon = daemon_config.load(config)
    except daemon_config.DaemonConfigError as e:
        daemon, daemon_why = None, str(e)
    vroot = vendor_root()
    for pkg in VENDOR_PACKAGES:
        if not os.path.isdir(os.path.join(vroot, pkg)):
            die(f"{os.path.join(vroot, pkg)} is missing: run scripts/install-deps.sh (installs the page's "
                "libraries from npm)")
    served, urdf_text = mesh_table(model)
    channels = daemon["lcm"]["channels"] if daemon else None
    meta = {"mode": "live" if a.live else "log", "channels": channels, "config": os.path.basename(config),
            "flags": [[b, n] for b, n in fr.FLAGS], "warn_flags": list(fr.WARN_FLAGS), "states": fr.STATE_NAMES,
            "rig": page_meta(model), "joint_names": model.joints,
            "sensor_names": [s["name"] for s in model.segments], "locked": model.locked}
    app = {"urdf_text": urdf_text, "meshes": served, "mesh_cache": {}, "meta": meta, "log": None,
           "broadcaster": None}
    if a.log:
        try:
            log = lcmlog.Log(a.log)
            doc = logdoc.LogDocument(log, model, a.log_rate, channels)
        except lcmlog.LogError as e:
            die(str(e))
        if doc.frames is None:
            die(f"{a.log}: no residual_t messages ({doc.counts['contacts']} contacts, {doc.counts['status']} "
                "status messages)")
        app["log"] = doc
        meta["joint_names"], meta["sensor_names"] = doc.joint_names, doc.sensor_names
        app["log_json"] = json.dumps(doc.document(), separators=(",", ":"))
        app["log_gz"] = gzip.compress(app["log_json"].encode(), 6)
        log.close()
        meta["log"] = {"name": os.path.basename(a.log), "duration": doc.duration, "counts": doc.counts,
                       "bytes": len(app["log_json"]), "bytes_gzip": len(app["log_gz"])}
        app["state"] = lambda: {"mode": "log", "counts": doc.counts, "frames": len(doc.frames["t"]),
                                "contacts": len(doc.contacts), "status": len(doc.status), "events": len(doc.events),
                                "log_bytes": len(app["log_json"]), "log_bytes_gzip": len(app["log_gz"])}
        what = f"{a.log}: {doc.counts['residual']} residuals, {doc.counts['contacts']} contacts, " \
               f"{doc.counts['status']} status messages, {doc.counts['events']} events over {doc.duration:.2f} s" + \
               (f" ({doc.problems})" if doc.problems else "")
    else:
        if daemon is None and not a.url:
            die(f"--live needs the daemon's configuration (its LCM URL and channels): {daemon_why}")
        url = a.url or daemon["lcm"]["url"]
        channels = channels or {"residual": "CONTACTD_RESIDUAL", "contacts": "CONTACTD_CONTACTS",
                                "status": "CONTACTD_STATUS", "events": "CONTACTD_EVENTS"}
        meta["channels"] = channels
        # A receive buffer for 8 kHz residuals (a Python subscriber that
        # waits for the GIL a few ms must not lose the status among them).
        sub_url = url if "recv_buf_size" in url else url + ("&" if "?" in url else "?") + "recv_buf_size=4194304"
        try:
            live = Live(sub_url, channels, model,
                        local_only=not (a.network or (daemon is not None and daemon["lcm"].get("network", False))))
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
    if a.log and app["log"].problems:
        print(f"contactd-view: {a.log}: {app['log'].problems}: the sound events shown", file=sys.stderr, flush=True)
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

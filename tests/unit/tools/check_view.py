"""contactd-view in a real browser (Debian's chromium, headless, driven by
playwright-core through tests/unit/tools/view_browser.mjs), on the demo's
scenario (tests/scenarios/multi_contact.yaml: contactd-sim, then contactd
--replay --lcm-log), in a private network namespace with nothing but
loopback:

- log mode at t = 1.7 s (all three contacts on): no console error, no page
  error, no failed request, every request to the view's own address; the
  contacts the page drew are the log's (read here with the lcm package), its
  segment wrenches equal the daemon's own isolation (contact_t.force_base of
  the same tick), its health badge is the log's status; in the screenshot,
  each contact point of the log, projected with the page's camera, is in its
  segment's colour, and the centres of the robot's collision spheres, placed
  by Pinocchio's forward kinematics at the log's q, show their segment's tint;
  the corner of the scene is background;
- the same at t = 0.1 s (before any contact): no marker colour where the
  markers were (the colour test can fail);
- the numbers: the segment wrench table (|f| and |m| about each sensor's
  origin) equals `contactd --replay`'s JSON lines of the same tick (their
  residuals' subtraction, moved to the sensor with Pinocchio's sensor
  position); every event of the log is a mark on the time slider; plots
  have labelled axes; the play icon is drawn (SVG), not a font glyph; the
  page shows no path of this machine;
- visual meshes: the reference rig's (PyPI example-robot-data's Panda
  meshes) are loaded, each once; with a description whose visual meshes are
  not installed, none is asked for and the collision shapes are drawn;
- every configuration in config/ and tests/published/ (sensors declared with
  `between:` included): the page draws its robot, every link of it;
- live: contactd-view --live while lcm-logplayer plays the log on a ttl=0
  URL: the page draws contacts that are messages of the log, in their
  colours; its plots follow the stream to its end; once the stream has
  stopped the badge says so (grey).

Screenshots: build/view-test/view-log.png (also docs/contactd-view.png,
copied by hand from a run), view-log-t0.png, view-live.png, view-<config>.png.

  check_view.py PYTHON URL"""
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fixtures as fx  # noqa: E402
import lcm  # noqa: E402
import numpy as np  # noqa: E402
from contactd import contacts_t, residual_t, status_t  # noqa: E402

python, url = sys.argv[1:3]
REPO = fx.REPO
OUT = os.path.join(REPO, "build", "view-test")
BG = (0xf2, 0xf2, 0xf2)
failures = []
started = time.monotonic()


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        failures.append(what)
    return cond


def hexrgb(h):
    h = h.lstrip("#")
    return tuple(int(h[i:i + 2], 16) for i in (0, 2, 4))


# ---------------------------------------------------------------- the log

os.makedirs(OUT, exist_ok=True)
scen = os.path.join(OUT, "multi_contact")
log_path = os.path.join(OUT, "demo.lcm")
r = subprocess.run(["build/bin/contactd-sim", "tests/scenarios/multi_contact.yaml", "--out", scen, "--no-samples"],
                   capture_output=True, text=True)
check(r.returncode == 0, f"contactd-sim multi_contact ({r.stderr.strip()[-200:]!r})")
jsonl_path = os.path.join(OUT, "demo.jsonl")
r = subprocess.run(["build/bin/contactd", "--config", "config/rig.yaml", "--replay", os.path.join(scen, "can.log"),
                    "--lcm-log", log_path, "--output", jsonl_path, "--streams", "default,residuals/1"],
                   capture_output=True, text=True)
check(r.returncode == 0, f"contactd --replay ({r.stderr.strip()[-200:]!r})")

res_by_tick, con_by_tick, contacts, status, events = {}, {}, [], [], []
t0 = None
ev_log = lcm.EventLog(log_path, "r")
for ev in ev_log:
    if ev.channel == "CONTACTD_RESIDUAL":
        m = residual_t.decode(ev.data)
        t0 = m.utime if t0 is None else t0
        res_by_tick[m.tick] = m
    elif ev.channel == "CONTACTD_CONTACTS":
        m = contacts_t.decode(ev.data)
        con_by_tick[m.tick] = m
        contacts.append(m)
    elif ev.channel == "CONTACTD_STATUS":
        status.append(status_t.decode(ev.data))
    elif ev.channel == "CONTACTD_EVENTS":
        events.append(ev)
ev_log.close()
check(len(contacts) > 1000 and t0 is not None, f"the log holds residuals and contacts ({len(contacts)} contacts)")


def last_before(msgs, t):
    best = None
    for m in msgs:
        if (m.utime - t0) * 1e-6 <= t:
            best = m
    return best


# ---------------------------------------------------------------- geometry

import yaml  # noqa: E402
import pinocchio as pin  # noqa: E402
from matplotlib import image as mpimg  # noqa: E402

with open("config/rig.yaml") as fh:
    rig_cfg = yaml.safe_load(fh)
LOCKED = rig_cfg["model"]["locked"]
URDF = os.path.join(REPO, "config", "rig.urdf")
pmodel = pin.buildModelFromUrdf(URDF)
pgeom = pin.buildGeomFromUrdf(pmodel, URDF, pin.COLLISION)


def sphere_centres(q_by_name):
    """(link, centre, radius) of every collision sphere, by Pinocchio."""
    q = pin.neutral(pmodel)
    for j in range(1, pmodel.njoints):
        name = pmodel.names[j]
        q[pmodel.idx_qs[j]] = q_by_name.get(name, LOCKED.get(name, 0.0))
    data, gdata = pmodel.createData(), pgeom.createData()
    pin.forwardKinematics(pmodel, data, q)
    pin.updateGeometryPlacements(pmodel, data, pgeom, gdata)
    out = []
    for i, g in enumerate(pgeom.geometryObjects):
        if type(g.geometry).__name__ == "Sphere":
            link = re.sub(r"_\d+$", "", g.name)     # urdfdom's naming: <link>_<index>
            out.append((link, np.array(gdata.oMg[i].translation), g.geometry.radius))
    return out


def project(shot, p):
    """Pixel (x, y) of base-frame point p in the screenshot."""
    M = np.array(shot["viewProjection"]).reshape(4, 4).T     # three.js keeps column-major
    c = M @ np.append(p, 1.0)
    ndc = c[:3] / c[3]
    left, top, w, h = shot["canvasRect"]
    s = shot["devicePixelRatio"]
    return ((left + (ndc[0] + 1) / 2 * w) * s, (top + (1 - ndc[1]) / 2 * h) * s)


def disc(img, xy, radius):
    x0, y0 = int(round(xy[0])), int(round(xy[1]))
    pts = []
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            if dx * dx + dy * dy <= radius * radius and 0 <= y0 + dy < img.shape[0] and 0 <= x0 + dx < img.shape[1]:
                pts.append(img[y0 + dy, x0 + dx, :3])
    return np.array(pts)


def share_close(pts, rgb, tol=12):
    if len(pts) == 0:
        return 0.0
    return float(np.mean(np.all(np.abs(pts.astype(int) - np.array(rgb)) <= tol, axis=1)))


def chroma(rgb):
    v = np.asarray(rgb, dtype=float)
    return v / max(v.sum(), 1.0)


# ---------------------------------------------------------------- the browser

def serve(args, env=None):
    p = subprocess.Popen(["build/bin/contactd-view", *args, "--port", "0"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = p.stdout.readline()
        if not line:
            break
        m = re.search(r"open (http://\S+)", line)
        if m:
            return p, m.group(1)
    p.kill()
    out, err = p.communicate()
    raise SystemExit(f"FAIL: contactd-view {' '.join(args)} did not start: {err.strip()[-300:]}")


def browse(page_url, name, *extra):
    png, js = os.path.join(OUT, name + ".png"), os.path.join(OUT, name + ".json")
    for f in (png, js):
        if os.path.exists(f):
            os.remove(f)
    t = time.monotonic()
    r = subprocess.run(["node", "tests/unit/tools/view_browser.mjs", page_url, png, js, *extra],
                       capture_output=True, text=True, timeout=180)
    took = time.monotonic() - t
    shot = json.load(open(js)) if os.path.exists(js) else {"error": r.stderr.strip()}
    check(r.returncode == 0 and "error" not in shot,
          f"{name}: the page loaded and became ready in {took:.1f} s ({shot.get('error', '')[:300]})")
    shot["png"] = png
    shot["img"] = (mpimg.imread(png)[:, :, :3] * 255).round().astype(np.uint8) if os.path.exists(png) else None
    return shot


def check_clean(shot, base, name):
    errors = [c["text"] for c in shot.get("console", []) if c["type"] == "error"]
    check(not errors, f"{name}: no console errors {errors[:3]}")
    check(not shot.get("pageErrors"), f"{name}: no page errors {shot.get('pageErrors', [])[:3]}")
    check(not shot.get("failedRequests"), f"{name}: no failed requests {shot.get('failedRequests', [])[:3]}")
    foreign = [u for u in shot.get("requests", []) if not u.startswith(base)]
    check(shot.get("requests") and not foreign,
          f"{name}: all {len(shot.get('requests', []))} requests went to {base} (others: {foreign[:3]})")


meta = None


def check_scene(shot, name, expect_contacts):
    """Markers and robot in the screenshot; returns the marker share of each
    contact point given in expect_contacts [(segment, point)]."""
    img = shot["img"]
    colors = {s["name"]: s["color"] for s in meta["rig"]["segments"]}
    shares = {}
    for seg, p in expect_contacts:
        xy = project(shot, np.array(p))
        shares[seg] = share_close(disc(img, xy, 4), hexrgb(colors[seg]))
    return shares


def check_robot(shot, name, q_by_name, tints):
    img = shot["img"]
    link_seg = {ln: s["name"] for s in meta["rig"]["segments"] for ln in s["links"]}
    refs = {seg: chroma(hexrgb(t)) for seg, t in tints.items()}
    right = total = 0
    wrong = []
    for link, c, radius in sphere_centres(q_by_name):
        seg = link_seg.get(link)
        if seg is None:
            continue
        x, y = project(shot, c)
        left, top, w, h = shot["canvasRect"]
        if not (left + 5 < x < left + w - 5 and top + 5 < y < top + h - 5):
            continue
        pts = disc(img, (x, y), 2)
        px = pts.mean(axis=0)
        total += 1
        near = min(refs, key=lambda s: np.linalg.norm(chroma(px) - refs[s]))
        bg = np.all(np.abs(px - np.array(BG)) <= 6)
        if near == seg and not bg:
            right += 1
        else:
            wrong.append(f"{link}@({x:.0f},{y:.0f})={px.round().astype(int).tolist()}->{near}")
    # A sphere's centre can be hidden behind a nearer link of another segment
    # or under a label: most, not all, must show their own tint.
    check(total >= 12 and right >= 0.75 * total,
          f"{name}: {right} of {total} collision-sphere centres (Pinocchio FK at the log's q) show their "
          f"segment's tint {wrong[:4]}")
    left, top, w, h = [int(v) for v in shot["canvasRect"]]
    corner = img[top + 4:top + 24, left + w - 24:left + w - 4].reshape(-1, 3)
    check(share_close(corner, BG, 2) == 1.0, f"{name}: the scene's top-right corner is background")


# bad input: one line naming what is wrong, a non-zero exit, before any serving
junk = os.path.join(OUT, "junk.lcm")
with open(junk, "w") as fh:
    fh.write("no LCM here\n")
for args, want_rc, want in (([], 2, "give either an LCM log or --live"), ([log_path, "--live"], 2, "either"),
                            ([junk], 1, "junk.lcm: not an LCM log"), ([log_path, "--config", "/nonexistent.yaml"], 1,
                                                                     "/nonexistent.yaml: no such configuration")):
    r = subprocess.run(["build/bin/contactd-view", *args, "--port", "0"], capture_output=True, text=True, timeout=60)
    check(r.returncode == want_rc and want in r.stderr and len(r.stderr.strip().splitlines()) == 1,
          f"contactd-view {' '.join(os.path.basename(a) for a in args)}: exit {r.returncode}, {r.stderr.strip()!r}")

view_log, base = serve([log_path])
import urllib.request  # noqa: E402
meta = json.load(urllib.request.urlopen(base + "api/meta"))
T = 1.7
shot = browse(base + f"?t={T}&collision=1&visual=0", "view-log-shapes")
check_clean(shot, base, "log t=1.7")
want = last_before(contacts, T)
drawn = shot.get("contactsMsg") or {}
check(want is not None and len(want.contacts) == 3, f"the log has three contacts at t={T} s")
check(drawn and abs(drawn["tick"] - want.tick) <= 80,
      f"the page drew the contacts message of tick {drawn.get('tick')} (the log's last before {T} s: {want.tick}; "
      "the view keeps one per 10 ms = 80 ticks)")
log_msg = con_by_tick.get(drawn.get("tick"))
same = log_msg is not None and len(log_msg.contacts) == len(drawn["contacts"]) and all(
    a.segment == b["segment"] and a.link == b["link"] and a.flags == b["flags"] and
    np.allclose(a.point_base, b["point_base"], atol=1e-12) and np.allclose(a.force_base, b["force_base"], atol=1e-12)
    for a, b in zip(log_msg.contacts, drawn["contacts"]))
check(same, "the page's contacts equal the log's message of that tick (segment, link, flags, point, force)")
check(sorted(c["segment"] for c in shot["drawn"]["contacts"]) == sorted(k.segment for k in log_msg.contacts) and
      all(c["localized"] for c in shot["drawn"]["contacts"]), "a marker for each of them, each localized")
# segment wrenches: the view's subtraction against the daemon's isolation
ftick = shot.get("tick")
iso = con_by_tick.get(ftick)
dw = {w["segment"]: w["force"] for w in shot["drawn"]["wrenches"]}
check(iso is not None and all(np.allclose(dw.get(k.segment, [np.nan] * 3), k.force_base, rtol=1e-9, atol=1e-9)
                              for k in iso.contacts),
      f"segment wrenches drawn at tick {ftick} equal contact_t.force_base of that tick "
      f"({ {k: np.round(v, 2).tolist() for k, v in dw.items()} })")
st = last_before(status, T)
check(shot.get("stateText") == st.state_name, f"health badge {shot.get('stateText')!r} = the log's {st.state_name!r}")
points = [(k.segment, list(k.point_base)) for k in log_msg.contacts]
shares = check_scene(shot, "log t=1.7", points)
for seg, s in shares.items():
    check(s >= 0.8, f"log t=1.7: the {seg} contact point is in {seg}'s colour ({s:.0%} of a 4-px disc)")
frame_q = dict(zip(res_by_tick[ftick].joint_names, res_by_tick[ftick].q))
# the page's tints (three.js mixes them in linear light): asked of the page
tints = shot.get("tints") or {}
check(len(tints) == len(meta["rig"]["segments"]), f"the page reports its link tints {tints}")
check_robot(shot, "log t=1.7", frame_q, tints)

shot0 = browse(base + "?t=0.1&collision=1&visual=0", "view-log-t0")
check_clean(shot0, base, "log t=0.1")
check(not shot0["drawn"]["contacts"], "log t=0.1: no contact drawn before the first contact")
shares0 = check_scene(shot0, "log t=0.1", points)
check(all(s < 0.2 for s in shares0.values()),
      f"log t=0.1: no marker colour where the contacts will be ({ {k: f'{v:.0%}' for k, v in shares0.items()} })")
view_log.terminate()
view_log.wait(10)

# ---------------------------------------------------------------- the flags that matter

# A synthetic log (tests/unit/tools/fixtures.py) with a grazing contact, one
# that is not a pure force (no point) and one whose line misses: the page
# must draw the cage, the dashed central axes and say so, without an error.
from contactd import contact_t  # noqa: E402
flag_log = os.path.join(OUT, "flags.lcm")
fl = lcm.EventLog(flag_log, "w", overwrite=True)
F = contact_t
for i in range(200):
    tick = 8 * i
    r_ = fx.residual(tick)
    r_.utime = 1_000_000 + tick * 125
    r_.q = [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]
    r_.sensor_valid = [True] * 3
    fl.write_event(r_.utime, "CONTACTD_RESIDUAL", r_.encode())
    if i == 0:
        st_ = fx.status(tick)
        st_.utime, st_.state, st_.state_name = r_.utime, status_t.STATE_RUNNING, "RUNNING"
        fl.write_event(st_.utime, "CONTACTD_STATUS", st_.encode())
    if i >= 100:
        graze = fx.contact("ee_ft", "panda_hand", [0.52, -0.03, 0.57], [-12.0, 3.0, 0.0],
                           F.FLAG_LOCALIZED | F.FLAG_GRAZING, onset=800)
        npf = fx.contact("base_ft", "", [0.0, 0.0, 0.0], [15.0, 0.0, 5.0], F.FLAG_NOT_PURE_FORCE, onset=800)
        npf.moment_base = [0.0, 4.0, 3.0]
        miss = fx.contact("ui_ft", "", [0.0, 0.0, 0.0], [0.0, 0.0, 9.0], F.FLAG_LINE_MISSES, onset=800)
        miss.moment_base = [0.0, -6.0, 0.0]
        c_ = fx.contacts(tick, [graze, npf, miss])
        fl.write_event(c_.utime, "CONTACTD_CONTACTS", c_.encode())
    if i == 150:
        # A datagram crafted to crash decoders (a string length of
        # 0xFFFFFFFF): the view must skip and count it, not die.
        fl.write_event(1_000_000 + tick * 125, "CONTACTD_CONTACTS", fx.crafted_contacts()[0])
fl.close()
view_flags, fbase = serve([flag_log])
shotf = browse(fbase + "?t=0.18", "view-flags")
fstate = json.load(urllib.request.urlopen(fbase + "api/state"))
check(fstate.get("counts", {}).get("bad") == 1, f"flags log: the crafted event skipped and counted ({fstate.get('counts')})")
check_clean(shotf, fbase, "flags")
dc = {c["segment"]: c for c in shotf["drawn"]["contacts"]}
check(set(dc) == {"ee_ft", "base_ft", "ui_ft"} and dc["ee_ft"]["localized"] and
      "grazing" in dc["ee_ft"]["flags"], f"flags: the grazing contact is drawn at its point ({dc.get('ee_ft')})")
for seg, f_, m_ in (("base_ft", [15.0, 0.0, 5.0], [0.0, 4.0, 3.0]), ("ui_ft", [0.0, 0.0, 9.0], [0.0, -6.0, 0.0])):
    axis = np.cross(f_, m_) / np.dot(f_, f_)
    got = dc.get(seg, {}).get("axis")
    check(got is not None and not dc[seg]["localized"] and np.allclose(got, axis, atol=1e-12),
          f"flags: {seg} without a point: its central axis through f×m/|f|² = {axis.round(4).tolist()} ({got})")
view_flags.terminate()
view_flags.wait(10)
gp = project(shotf, np.array([0.52, -0.03, 0.57]))
check(share_close(disc(shotf["img"], gp, 4), hexrgb(meta["rig"]["segments"][2]["color"])) >= 0.8,
      "flags: the grazing contact's point is in ee_ft's colour")

# ---------------------------------------------------------------- the picture, the numbers, the meshes

view_log, base = serve([log_path])
shotv = browse(base + f"?t={T}", "view-log")
check_clean(shotv, base, "log t=1.7, visual meshes")
pkg_visual = os.path.join(__import__("sysconfig").get_paths()["purelib"], "cmeel.prefix", "share",
                          "example-robot-data", "robots", "panda_description", "meshes", "visual")
want_meshes = sorted(f for f in os.listdir(pkg_visual) if f.endswith(".dae"))
mesh_reqs = sorted({u.rsplit("/", 1)[1] for u in shotv.get("requests", []) if "/mesh/" in u})
check(shotv.get("meshes", {}).get("failed") == 0 and shotv["meshes"].get("loaded") == 11 and mesh_reqs == want_meshes,
      f"visual meshes: the rig's 11 visuals loaded from its 10 mesh files ({shotv.get('meshes')}, {mesh_reqs})")
for where in (REPO, "/tmp", "/root", "/home"):
    check(where not in shotv.get("bodyText", ""), f"the page shows no path under {where} (a picture for the docs)")
check("<svg" in shotv.get("playHTML", "") and "▶" not in shotv.get("playHTML", ""),
      "the play button is an SVG icon, not a font glyph")
labels = shotv.get("axisLabels", [])
check("t (s)" in labels and "N·m" in labels and "N" in labels, f"plot axes labelled with units {sorted(set(labels))}")
n_events = sum(1 for _ in events)
check(shotv.get("eventMarks") == n_events and n_events >= 6, f"every event of the log on the time slider "
      f"({shotv.get('eventMarks')} marks, {n_events} events)")
# The numbers against `contactd --replay`'s JSON lines of the same tick:
# a segment's wrench is its sensor's residual minus those directly below,
# its moment taken about the sensor origin (Pinocchio places the sensors).
jl = {}
with open(jsonl_path) as fh:
    for line in fh:
        rec = json.loads(line)
        if rec.get("type") == "residual":
            jl[rec["tick"]] = rec
ftick = shotv.get("tick")
rec = jl.get(ftick)
table = {r_["segment"]: r_ for r_ in shotv.get("sensorsTable", [])}
sensor_link = {"base_ft": "panda_link0", "ui_ft": "ui_handle", "ee_ft": "ee_ft_link"}
children = {"base_ft": ["ui_ft", "ee_ft"], "ui_ft": [], "ee_ft": []}
if check(rec is not None, f"the JSON lines hold the residuals of the tick the page shows ({ftick})"):
    rb = {x["name"]: np.array(x["r_base"], dtype=float) for x in rec["sensors"]}
    q = pin.neutral(pmodel)
    qn = dict(zip(res_by_tick[ftick].joint_names, res_by_tick[ftick].q))
    for j in range(1, pmodel.njoints):
        q[pmodel.idx_qs[j]] = qn.get(pmodel.names[j], LOCKED.get(pmodel.names[j], 0.0))
    pdata = pmodel.createData()
    pin.framesForwardKinematics(pmodel, pdata, q)
    bad = []
    for seg in ("base_ft", "ui_ft", "ee_ft"):
        w = rb[seg] - sum((rb[c] for c in children[seg]), np.zeros(6))
        p = pdata.oMf[pmodel.getFrameId(sensor_link[seg])].translation
        fn, mn = np.linalg.norm(w[:3]), np.linalg.norm(w[3:] - np.cross(p, w[:3]))
        got = table.get(seg, {})
        if got.get("f") != f"{fn:.2f}" or got.get("m") != f"{mn:.3f}":
            bad.append(f"{seg}: page |f| {got.get('f')} |m| {got.get('m')}, JSON lines {fn:.2f} {mn:.3f}")
    check(not bad, f"segment wrench table at tick {ftick} = the JSON lines' (|f|, |m| about the sensor) "
          f"{bad or [(k, v['f'], v['m']) for k, v in table.items()]}")
view_log.terminate()
view_log.wait(10)

# a description whose visual meshes are not installed: none asked for
cfg_dir = os.path.join(OUT, "no-meshes")
os.makedirs(cfg_dir, exist_ok=True)
with open(URDF) as fh:
    text = fh.read().replace("package://example-robot-data/robots/panda_description/meshes/visual/",
                             "package://not-installed/meshes/")
with open(os.path.join(cfg_dir, "rig.urdf"), "w") as fh:
    fh.write(text)
with open(os.path.join(REPO, "config", "rig.yaml")) as fh:
    text = fh.read().replace("dbc: rig.dbc", f"dbc: {REPO}/config/rig.dbc")
with open(os.path.join(cfg_dir, "rig.yaml"), "w") as fh:
    fh.write(text)
view_nm, nbase = serve([log_path, "--config", os.path.join(cfg_dir, "rig.yaml")])
shotn = browse(nbase + f"?t={T}", "view-no-meshes")
check_clean(shotn, nbase, "no visual meshes")
check(shotn.get("meshes", {}).get("offered") == 0 and not [u for u in shotn.get("requests", []) if "/mesh/" in u],
      f"visual meshes not installed: none asked for ({shotn.get('meshes')})")
view_nm.terminate()
view_nm.wait(10)

# ---------------------------------------------------------------- every configuration

configs = sorted(glob.glob(os.path.join(REPO, "config", "*.yaml")) + glob.glob(os.path.join(REPO, "tests", "published",
                                                                                           "*.yaml")))
for c in configs:
    name = os.path.splitext(os.path.basename(c))[0]
    info = subprocess.run(["build/bin/contactd-model", "info", "--config", c], capture_output=True, text=True,
                          env=dict(os.environ, AMENT_PREFIX_PATH=os.path.join(
                              __import__("sysconfig").get_paths()["purelib"], "cmeel.prefix")))
    if not check(info.returncode == 0, f"{name}: contactd-model info ({info.stderr.strip()[-160:]!r})"):
        continue
    nlinks = len(json.loads(info.stdout)["links"])
    try:
        vc, cbase = serve([log_path, "--config", c])
    except SystemExit as e:
        check(False, f"{name}: contactd-view serves it ({e})")
        continue
    shotc = browse(cbase + "?t=0.5", f"view-{name}")
    check_clean(shotc, cbase, name)
    check(shotc.get("robotLinks") == nlinks, f"{name}: the page's robot has the model's {nlinks} links "
          f"({shotc.get('robotLinks')})")
    vc.terminate()
    vc.wait(10)

# ---------------------------------------------------------------- live

# (the description without its visual meshes: the page is ready sooner)
view_live, lbase = serve(["--live", "--url", url, "--config", os.path.join(cfg_dir, "rig.yaml")])
stop = threading.Event()


def player():
    """Plays the log until one whole playback went to a connected page,
    then stops: the page must then say that nothing arrives any more."""
    lc_ = lcm.LCM(url)
    while not stop.is_set():
        # Crafted datagrams first, so they arrive while the page is open.
        for d in fx.crafted_contacts():      # must be skipped and counted
            lc_.publish("CONTACTD_CONTACTS", d)
        sent = json.load(urllib.request.urlopen(lbase + "api/state")).get("batches_sent", 0)
        subprocess.run(["lcm-logplayer", "-l", url, log_path], capture_output=True, timeout=60)
        if sent > 0:
            break


threading.Thread(target=player, daemon=True).start()
shotl = browse(lbase, "view-live", "--contacts", "--timeout", "120", "--after-end", "3")
stop.set()
state = json.load(urllib.request.urlopen(lbase + "api/state"))
for _ in range(20):      # the view decodes at its frame rate: give the last batch time to be taken
    if state.get("bad", 0) >= 1:
        break
    time.sleep(0.25)
    state = json.load(urllib.request.urlopen(lbase + "api/state"))
view_live.terminate()
view_live.wait(10)
check_clean(shotl, lbase, "live")
check(shotl.get("mode") == "live" and shotl.get("batches", 0) > 0, f"live: {shotl.get('batches')} batches arrived")
dl = shotl.get("contactsMsg") or {"contacts": [], "tick": None}
lm = con_by_tick.get(dl["tick"])
check(lm is not None and [k.segment for k in lm.contacts] == [c["segment"] for c in dl["contacts"]] and
      all(np.allclose(a.point_base, b["point_base"], atol=1e-12) for a, b in zip(lm.contacts, dl["contacts"])),
      f"live: the contacts drawn (tick {dl['tick']}) are the log's message of that tick")
live_points = [(k.segment, list(k.point_base)) for k in (lm.contacts if lm else []) if k.flags & 1]
sl = check_scene(shotl, "live", live_points)
check(live_points and all(s >= 0.8 for s in sl.values()),
      f"live: each contact point in its segment's colour ({ {k: f'{v:.0%}' for k, v in sl.items()} })")
rcv = state.get("received", {})
check(rcv.get("residual", 0) > 1000 and rcv.get("contacts", 0) > 100 and rcv.get("status", 0) > 0,
      f"live: the subscriber received {rcv}")
check(state.get("bad", 0) >= 1, f"live: crafted datagrams skipped and counted ({state.get('bad')})")
end = shotl.get("afterEnd") or {}
check(end.get("stateClass") == "state STALE" and "nothing received" in end.get("cause", ""),
      f"live: once the stream has stopped the badge says so ({end.get('stateClass')!r}, {end.get('cause')!r})")
pl = end.get("plotted") or {}
check(pl.get("tEnd") is not None and end.get("t") is not None and abs(pl["tEnd"] - end["t"]) < 1e-9 and
      end["t"] > 2.5, f"live: the plots follow the stream to its last frame (plots end at {pl.get('tEnd')}, robot at "
      f"{end.get('t')})")
check(end.get("liveEvents", 0) >= 1, f"live: events arrive ({end.get('liveEvents')})")

print(f"view: browser test took {time.monotonic() - started:.1f} s; screenshots "
      f"{shot['png']} {shot0['png']} {shotl['png']}")
print(f"view: {len(failures) == 0 and 1 or 0} passed, {len(failures) and 1 or 0} failed"
      + (f" ({len(failures)} checks: {failures[:3]})" if failures else ""))
sys.exit(1 if failures else 0)

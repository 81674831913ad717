#!/usr/bin/env python3
"""contactd-canopen: CANopen drives and sensors, configured outside the daemon.

The real-time daemon reads a DBC and a YAML; it configures nothing over
SDO. This tool, on the `canopen` package (EDS/DCF, SDO), turns a device's
EDS (or DCF) plus a mapping -- which objects each node's TPDOs carry, and how
the drive's units become SI -- into both, and writes the same mapping to the
nodes over SDO, so that what the drive sends and what contactd decodes are
one definition (docs/devices.md, "CiA 402 drives").

  contactd-canopen objects EDS
      the objects a TPDO can map (index, name, type), for writing a mapping
  contactd-canopen generate MAPPING.yaml --dbc OUT.dbc --yaml OUT.yaml
      the DBC of the TPDOs and the daemon's YAML fragment (buses:, devices:)
  contactd-canopen write MAPPING.yaml --iface vcan0 [--store]
      the mapping over SDO to every node of the mapping (each put in
      pre-operational first; contactd's NMT start makes it operational);
      --store makes the node keep it across power cycles (0x1010)
  contactd-canopen check MAPPING.yaml --iface vcan0
      reads the nodes' mapping back over SDO and compares it with the file

The mapping (YAML), one per bus:

  eds: drive.eds                 # relative to the mapping's directory
  bus: {name: can0, iface: vcan0, bitrate: 1000000, sync_hz: 1000, role: master}
  max_age_us: 2500               # the joints' sample age limit in the daemon
  nodes:
    - id: 1
      device: panda_joint1       # the joint of the model it is
      heartbeat_ms: 100          # its producer heartbeat (0x1017)
      tpdo:                      # transmission: sync (every SYNC) | event; the others are switched off
        - {pdo: 1, transmission: sync, objects: [0x6064, 0x6044, 0x6077]}
        - {pdo: 2, transmission: event, inhibit_ms: 10, objects: [0x6041]}
      position: {object: 0x6064, counts_per_rev: 524288, gear: 100}
      velocity: {object: 0x6044, unit: rpm, gear: 100}       # or counts_per_rev for increments/s
      torque: {object: 0x6077, rated_torque_mNm: 310, gear: 100}  # per mille of rated (CiA 402)
      status: {object: 0x6041, fault_bits: 0x0008}          # statusword bit 3: fault

Units: a position in increments becomes "rev" at the joint (1 / (counts per
revolution x gear)), a velocity "rpm" or "rev/s" at the joint, a torque per
mille of the motor's rated torque "Nm" at the joint (rated x gear / 10^6):
the DBC keeps the drive's integers and carries the scale, as the daemon
reads any DBC. Rated torque defaults to the node's 0x6076 in the EDS.
"""
import argparse
import os
import re
import sys

import yaml

# CiA 301 data types: (bits, signed, DBC value type)
TYPES = {0x1: (1, False), 0x2: (8, True), 0x3: (16, True), 0x4: (32, True), 0x5: (8, False),
         0x6: (16, False), 0x7: (32, False), 0x8: (32, True), 0x10: (24, True), 0x15: (64, True),
         0x16: (24, False), 0x1B: (64, False)}
FLOAT = {0x8}
TPDO_COB = {1: 0x180, 2: 0x280, 3: 0x380, 4: 0x480}


class Fail(Exception):
    pass


def import_od(path, node_id):
    import canopen
    try:
        return canopen.import_od(path, node_id)
    except Exception as e:  # the package raises several kinds
        raise Fail(f"{path}: cannot read it as an EDS/DCF: {e}")


def obj(od, index, where):
    try:
        o = od[index]
    except KeyError:
        raise Fail(f"{where}: object 0x{index:04X} is not in the EDS")
    if not hasattr(o, "data_type"):
        raise Fail(f"{where}: object 0x{index:04X} ({o.name}) is a record or an array, not a variable")
    if o.data_type not in TYPES:
        raise Fail(f"{where}: object 0x{index:04X} ({o.name}) has data type 0x{o.data_type:X}, not one a PDO maps")
    return o


def symbol(name):
    s = re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_").upper()
    return s or "OBJ"


def load_mapping(path):
    try:
        with open(path) as f:
            m = yaml.safe_load(f)
    except OSError as e:
        raise Fail(f"{path}: {e.strerror}")
    except yaml.YAMLError as e:
        raise Fail(f"{path}: not YAML: {e}")
    if not isinstance(m, dict):
        raise Fail(f"{path}: expected a mapping (eds:, bus:, nodes:)")
    for k in m:
        if k not in ("eds", "bus", "nodes", "max_age_us"):
            raise Fail(f"{path}: key '{k}': expected one of eds, bus, nodes, max_age_us")
    for k in ("eds", "bus", "nodes"):
        if k not in m:
            raise Fail(f"{path}: key '{k}': expected it, got nothing")
    eds = m["eds"]
    if not os.path.isabs(eds):
        eds = os.path.join(os.path.dirname(os.path.abspath(path)), eds)
    m["eds"] = eds
    bus = m["bus"]
    for k in ("name", "iface", "sync_hz"):
        if k not in bus:
            raise Fail(f"{path}: key 'bus.{k}': expected it, got nothing")
    if bus.get("role", "master") not in ("master", "passive"):
        raise Fail(f"{path}: key 'bus.role': expected master or passive, got {bus['role']!r}")
    if not isinstance(m["nodes"], list) or not m["nodes"]:
        raise Fail(f"{path}: key 'nodes': expected a list of nodes")
    return m


class Signal:
    def __init__(self, name, start, bits, signed, is_float, factor, unit):
        self.name, self.start, self.bits, self.signed = name, start, bits, signed
        self.is_float, self.factor, self.unit = is_float, factor, unit


def conversions(node, od, where):
    """object index -> (factor, unit) for the quantities the joint uses."""
    conv = {}
    g = lambda d: float(d.get("gear", 1.0))
    if "position" in node:
        p = node["position"]
        cpr = float(p["counts_per_rev"])
        conv[int(p["object"])] = (1.0 / (cpr * g(p)), "rev", "position")
    if "velocity" in node:
        v = node["velocity"]
        if "counts_per_rev" in v:      # increments per second
            conv[int(v["object"])] = (1.0 / (float(v["counts_per_rev"]) * g(v)), "rev/s", "velocity")
        else:
            unit = v.get("unit", "rpm")
            if unit not in ("rpm", "rev/s", "rad/s", "deg/s"):
                raise Fail(f"{where}: velocity.unit: expected rpm, rev/s, rad/s or deg/s, got {unit!r}")
            conv[int(v["object"])] = (1.0 / g(v), unit, "velocity")
    if "torque" in node:
        t = node["torque"]
        rated = t.get("rated_torque_mNm")
        if rated is None:
            o = obj(od, 0x6076, where + ": torque (rated torque)")
            rated = o.value if o.value is not None else o.default
            if rated is None:
                raise Fail(f"{where}: torque.rated_torque_mNm: the EDS has no default for 0x6076, give it")
        # per mille of the rated torque (mN m) at the motor, times the gear
        conv[int(t["object"])] = (float(rated) * 1e-3 * 1e-3 * g(t), "Nm", "torque")
    if "status" in node:
        conv[int(node["status"]["object"])] = (1.0, "", "status")
    return conv


def pdo_layout(path, m):
    """Per node: its TPDOs as (pdo, cob, transmission, signals, inhibit_ms), and the objects' roles."""
    out = []
    seen_cobs = {}
    for i, node in enumerate(m["nodes"]):
        where = f"{path}: nodes[{i}]"
        nid = int(node.get("id", 0))
        if not 1 <= nid <= 127:
            raise Fail(f"{where}.id: expected a node id 1..127, got {node.get('id')!r}")
        if "device" not in node:
            raise Fail(f"{where}.device: expected the joint (or sensor) the node is, got nothing")
        od = import_od(m["eds"], nid)
        conv = conversions(node, od, where)
        pdos = []
        for k, t in enumerate(node.get("tpdo", [])):
            pw = f"{where}.tpdo[{k}]"
            p = int(t.get("pdo", 0))
            if p not in TPDO_COB:
                raise Fail(f"{pw}.pdo: expected 1..4, got {t.get('pdo')!r}")
            trans = t.get("transmission", "sync")
            if trans not in ("sync", "event"):
                raise Fail(f"{pw}.transmission: expected sync or event, got {trans!r}")
            cob = TPDO_COB[p] + nid
            if cob in seen_cobs:
                raise Fail(f"{pw}: COB-ID 0x{cob:X} already used by {seen_cobs[cob]}")
            seen_cobs[cob] = pw
            bit = 0
            sigs = []
            for idx in t.get("objects", []):
                o = obj(od, int(idx), pw)
                bits, signed = TYPES[o.data_type]
                if int(idx) in conv:
                    factor, unit, role = conv[int(idx)]
                else:
                    factor, unit, role = 1.0, "", None
                name = f"N{nid}_{symbol(o.name)}"
                sigs.append((Signal(name, bit, bits, signed, o.data_type in FLOAT, factor, unit), int(idx), role))
                bit += bits
            if bit > 64:
                raise Fail(f"{pw}: its objects take {bit} bits, a PDO at most 64")
            if bit == 0:
                raise Fail(f"{pw}.objects: expected the objects it maps, got none")
            pdos.append(dict(pdo=p, cob=cob, trans=trans, sigs=sigs, len=(bit + 7) // 8,
                             inhibit_ms=float(t.get("inhibit_ms", 0)), name=f"N{nid}_TPDO{p}"))
        roles = {}
        for pd in pdos:
            for s, idx, role in pd["sigs"]:
                if role:
                    roles[role] = (pd, s)
        for need in ("position", "velocity", "torque"):
            if need in node and need not in roles:
                raise Fail(f"{where}.{need}: object 0x{int(node[need]['object']):04X} is in no TPDO of the node")
        out.append(dict(node=node, id=nid, od=od, pdos=pdos, roles=roles))
    return out


def fmt_num(x):
    r = repr(float(x))
    return r[:-2] if r.endswith(".0") else r


def write_dbc(m, layout, path, src):
    lines = ['VERSION ""', "", "NS_ :", "\tCM_", "\tSIG_VALTYPE_", "", "BS_:", "",
             "BU_: CONTACTD " + " ".join(f"NODE{n['id']}" for n in layout), ""]
    floats = []
    comments = []
    for n in layout:
        for pd in n["pdos"]:
            lines.append(f"BO_ {pd['cob']} {pd['name']}: {pd['len']} NODE{n['id']}")
            for s, idx, role in pd["sigs"]:
                sign = "-" if s.signed else "+"
                lines.append(f" SG_ {s.name} : {s.start}|{s.bits}@1{sign} ({fmt_num(s.factor)},0) [0|0] "
                             f"\"{s.unit}\" CONTACTD")
                if s.is_float:
                    floats.append(f"SIG_VALTYPE_ {pd['cob']} {s.name} : 1;")
                comments.append(f'CM_ SG_ {pd["cob"]} {s.name} "object 0x{idx:04X} of node {n["id"]}";')
            lines.append("")
    lines.append(f'CM_ "TPDOs of the CANopen nodes of bus {m["bus"]["name"]}, made by contactd-canopen from '
                 f'{os.path.basename(m["eds"])} and {os.path.basename(src)}: regenerate it, do not edit it.";')
    lines += comments + floats
    with open(path, "w", encoding="cp1252") as f:
        f.write("\n".join(lines) + "\n")


def write_yaml(m, layout, path, dbc_name):
    bus = m["bus"]
    sync_hz = float(bus["sync_hz"])
    msgs = {}
    for n in layout:
        for pd in n["pdos"]:
            # An event PDO (the statusword) comes when it changes: counted at
            # its inhibit rate, the most it can send.
            if pd["trans"] == "sync":
                msgs[pd["name"]] = {"rate_hz": sync_hz, "on_sync": True}
            else:
                msgs[pd["name"]] = {"rate_hz": 1000.0 / pd["inhibit_ms"] if pd["inhibit_ms"] > 0 else sync_hz}
    b = {"name": bus["name"], "iface": bus["iface"], "bitrate": int(bus.get("bitrate", 1000000)),
         "messages": msgs,
         "canopen": {"role": bus.get("role", "master"),
                     "nodes": [{"id": n["id"], "device": n["node"]["device"],
                                **({"heartbeat_ms": n["node"]["heartbeat_ms"]} if n["node"].get("heartbeat_ms") else {})}
                               for n in layout]}}
    age = int(m.get("max_age_us", round(2.5e6 / sync_hz)))
    joints = []
    for n in layout:
        r = n["roles"]
        if not all(k in r for k in ("position", "velocity", "torque")):
            continue
        j = {"name": n["node"]["device"]}
        for key, role in (("position", "position"), ("velocity", "velocity"), ("torque", "torque")):
            pd, s = r[role]
            j[key] = f"{pd['name']}.{s.name}"
        j["max_age_us"] = age
        if "status" in r:
            pd, s = r["status"]
            j["status"] = f"{pd['name']}.{s.name}"
            j["fault_bits"] = int(n["node"]["status"].get("fault_bits", 0x8))
        joints.append(j)
    doc = {"dbc": dbc_name, "buses": [b], "devices": {"joints": joints}}
    with open(path, "w") as f:
        f.write(f"# Made by contactd-canopen from {os.path.basename(m['eds'])}: the bus and the joints of\n"
                f"# its CANopen nodes, to merge into the daemon's configuration (docs/devices.md).\n")
        yaml.safe_dump(doc, f, sort_keys=False, default_flow_style=None, width=100)


def cmd_objects(a):
    od = import_od(a.eds, 1)
    for o in sorted((o for o in od.values()), key=lambda o: o.index):
        subs = [o] if hasattr(o, "data_type") else [s for s in o.values() if hasattr(s, "data_type")]
        for s in subs:
            if getattr(s, "pdo_mappable", False) and s.data_type in TYPES:
                bits, signed = TYPES[s.data_type]
                print(f"0x{s.index:04X}:{s.subindex:02X}  {'int' if signed else 'uint'}{bits:<3}  {s.name}")
    return 0


def cmd_generate(a):
    m = load_mapping(a.mapping)
    layout = pdo_layout(a.mapping, m)
    write_dbc(m, layout, a.dbc, a.mapping)
    dbc_name = os.path.relpath(a.dbc, os.path.dirname(os.path.abspath(a.yaml)))
    write_yaml(m, layout, a.yaml, dbc_name)
    n = sum(len(x["pdos"]) for x in layout)
    print(f"contactd-canopen: {len(layout)} nodes, {n} TPDOs -> {a.dbc}, {a.yaml}")
    return 0


def network(iface):
    import canopen
    net = canopen.Network()
    try:
        net.connect(interface="socketcan", channel=iface)
    except OSError as e:
        raise Fail(f"{iface}: cannot open: {e.strerror or e}")
    return net


def cmd_write(a, check_only=False):
    import canopen
    m = load_mapping(a.mapping)
    layout = pdo_layout(a.mapping, m)
    net = network(a.iface or m["bus"]["iface"])
    bad = 0
    try:
        for n in layout:
            node = canopen.RemoteNode(n["id"], n["od"])
            net.add_node(node)
            node.sdo.RESPONSE_TIMEOUT = a.timeout
            try:
                if not check_only:
                    # The mapping changes in pre-operational only (CiA 301).
                    node.nmt.state = "PRE-OPERATIONAL"
                node.tpdo.read()
                for pd in n["pdos"]:
                    t = node.tpdo[pd["pdo"]]
                    want = [(idx, s.bits) for s, idx, _ in pd["sigs"]]
                    if check_only:
                        have = [(v.index, v.length) for v in t.map]
                        tt = 1 if pd["trans"] == "sync" else 255
                        ok = have == want and t.enabled and t.trans_type == tt and t.cob_id == pd["cob"]
                        print(f"node {n['id']} TPDO{pd['pdo']}: {'as mapped' if ok else 'differs'}"
                              + ("" if ok else f" (node: cob 0x{t.cob_id:X}, type {t.trans_type}, "
                                 f"{[(hex(i), l) for i, l in have]}; file: cob 0x{pd['cob']:X}, type {tt}, "
                                 f"{[(hex(i), l) for i, l in want]})"))
                        bad += not ok
                        continue
                    t.clear()
                    for idx, bits in want:
                        t.add_variable(idx, 0, bits)
                    t.cob_id = pd["cob"]
                    t.trans_type = 1 if pd["trans"] == "sync" else 255
                    if pd["trans"] == "event" and pd["inhibit_ms"] > 0:
                        t.inhibit_time = int(round(pd["inhibit_ms"] * 10))   # 100 us units
                    t.enabled = True
                    t.save()
                # The TPDOs the mapping does not use send nothing (their EDS
                # defaults would put frames on the bus no DBC describes).
                used = {pd["pdo"] for pd in n["pdos"]}
                for p in range(1, 5):
                    if p in used:
                        continue
                    t = node.tpdo[p]
                    if check_only:
                        ok = not t.enabled
                        print(f"node {n['id']} TPDO{p}: {'off' if ok else 'enabled, but the mapping has none'}")
                        bad += not ok
                    elif t.enabled:
                        t.enabled = False
                        t.save()
                if not check_only:
                    hb = int(n["node"].get("heartbeat_ms", 0))
                    node.sdo[0x1017].raw = hb
                    if a.store:
                        node.store()   # 0x1010: "save" all parameters
                    print(f"node {n['id']}: {len(n['pdos'])} TPDOs written"
                          + (", stored" if a.store else "") + (f", heartbeat {hb} ms" if hb else ""))
            except canopen.SdoCommunicationError as e:
                raise Fail(f"node {n['id']}: no SDO answer ({e}): is it on {a.iface or m['bus']['iface']}?")
            except canopen.SdoAbortedError as e:
                raise Fail(f"node {n['id']}: the node refused: {e}")
    finally:
        net.disconnect()
    return 1 if bad else 0


def main(argv=None):
    p = argparse.ArgumentParser(prog="contactd-canopen", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("objects", help="the objects a TPDO can map")
    s.add_argument("eds")
    s = sub.add_parser("generate", help="the DBC and the daemon's YAML fragment")
    s.add_argument("mapping")
    s.add_argument("--dbc", required=True)
    s.add_argument("--yaml", required=True)
    for name in ("write", "check"):
        s = sub.add_parser(name, help="the mapping to the nodes over SDO" if name == "write" else
                           "the nodes' mapping against the file")
        s.add_argument("mapping")
        s.add_argument("--iface", help="SocketCAN interface (default: the mapping's bus.iface)")
        s.add_argument("--timeout", type=float, default=1.0, help="SDO response timeout, s")
        if name == "write":
            s.add_argument("--store", action="store_true", help="keep it across power cycles (0x1010)")
    a = p.parse_args(argv)
    try:
        if a.cmd == "objects":
            return cmd_objects(a)
        if a.cmd == "generate":
            return cmd_generate(a)
        return cmd_write(a, check_only=a.cmd == "check")
    except Fail as e:
        print(f"contactd-canopen: {e}", file=sys.stderr)
        return 1
    except (KeyError, ValueError, TypeError) as e:
        print(f"contactd-canopen: {getattr(a, 'mapping', '')}: bad mapping: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())

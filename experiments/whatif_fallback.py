"""Machines from parameters while platforms/gen_platforms.py has no
`machine` subcommand yet (issue 29 item 1 is another branch's): the same
interface, `--base NAME [--pe-rows R --pe-cols C] [--set NAME=VALUE ...]`,
made from the generator's own tables and platform_xml(). Used by
whatif_point.make_machine only when the generator does not know `machine`;
once it does, this module is not called. It knows fewer names than the
generator will (the base machine's own values, its cycle costs, the
router channel width), and refuses any other name in one line.
"""
import difflib
import os
import re
import sys

from pwsim_run import ROOT

sys.path.insert(0, os.path.join(ROOT, "platforms"))


class Refused(Exception):
    pass


def _value(text):
    try:
        return int(text)
    except ValueError:
        try:
            return float(text)
        except ValueError:
            return text


def _pow2(n, what):
    if n < 1 or n > 1024 or n & (n - 1):
        raise Refused("%s = %d is not a power of two from 1 to 1024" % (what, n))


def _simd(gen, entry, rows, cols, sets):
    name, title, m, r0, c0, *rest = entry
    m = dict(m, cycles=dict(m["cycles"]))
    over = dict(rest[0]) if rest else {}
    rows, cols = rows or r0, cols or c0
    _pow2(rows, "pe_rows")
    _pow2(cols, "pe_cols")
    channel_bits = 1
    known = set(m) | set(gen.COMMON) | {"cycles_" + k for k in m["cycles"]} | {"router_channel_bits_per_cycle"}
    for k, v in sets:
        if k == "router_channel_bits_per_cycle":
            channel_bits = float(v)
        elif k.startswith("cycles_") and k[7:] in m["cycles"]:
            m["cycles"][k[7:]] = _value(v)
        elif k in gen.COMMON:
            over[k] = _value(v)
        elif k in m and k not in ("family", "cycles"):
            m[k] = _value(v)
        else:
            near = difflib.get_close_matches(k, sorted(known), n=1)
            raise Refused("unknown machine property '%s'%s" % (k, " (nearest known: %s)" % near[0] if near else ""))
    crows = over.get("router_cluster_rows", gen.COMMON["router_cluster_rows"])
    ccols = over.get("router_cluster_cols", gen.COMMON["router_cluster_cols"])
    if rows % crows or cols % ccols:
        raise Refused("a %dx%d PE grid cannot hold %dx%d router clusters" % (rows, cols, crows, ccols))
    xml = gen.platform_xml(name, title + " (changed: set by the user)", m, rows, cols, over)
    if channel_bits != 1:
        # The router cluster's bw: the channel's bits per clock.
        bw = m["clock_hz"] * channel_bits
        xml = re.sub(r'(<cluster id="router"[^>]*bw=")[^"]*(")', lambda g: g.group(1) + gen.fmt(bw) + "bps" +
                     g.group(2), xml)
    return xml


def _mimd(gen, entry, sets):
    name, title, m, dims, per_node = entry
    m = dict(m, cycles=dict(m["cycles"]))
    known = {"torus_dims", "pes_per_node", "link_bandwidth_Bps"} | set(m) | {"cycles_" + k for k in m["cycles"]}
    for k, v in sets:
        if k == "torus_dims" and not isinstance(dims, str):
            dims = tuple(int(x) for x in str(v).split(","))
        elif k == "pes_per_node":
            per_node = int(v)
        elif k == "link_bandwidth_Bps":
            m["link_bw_Bps"] = float(v)
        elif k.startswith("cycles_") and k[7:] in m["cycles"]:
            m["cycles"][k[7:]] = _value(v)
        elif k in m and k not in ("family", "cycles"):
            m[k] = _value(v)
        else:
            near = difflib.get_close_matches(k, sorted(known), n=1)
            raise Refused("unknown machine property '%s'%s" % (k, " (nearest known: %s)" % near[0] if near else ""))
    return gen.mimd_platform_xml(name, title + " (changed: set by the user)", m, dims, per_node)


def machine_xml(base, rows, cols, sets):
    """The XML text, or Refused with a one-line reason."""
    import gen_platforms as gen
    for entry in gen.MACHINES:
        if entry[0] == base:
            return _simd(gen, entry, rows, cols, sets)
    for entry in gen.MIMD_MACHINES:
        if entry[0] == base:
            if rows or cols:
                raise Refused("--pe-rows/--pe-cols are for SIMD bases; %s is MIMD (set torus_dims)" % base)
            return _mimd(gen, entry, sets)
    names = [e[0] for e in gen.MACHINES + gen.MIMD_MACHINES]
    near = difflib.get_close_matches(base, names, n=1)
    raise Refused("unknown base machine '%s'%s" % (base, " (nearest known: %s)" % near[0] if near else ""))

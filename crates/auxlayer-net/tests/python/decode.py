#!/usr/bin/env python3
"""Subscribes to a running auxlayer network run and decodes its messages using only the
layout in docs/NETWORK.md (no auxlayer code). With --key it also checks the HMAC-SHA256
tags of the inter-layer messages.

Usage: decode.py ENDPOINT RUN [--key FILE] [--count N] [--timeout S]
Prints one JSON object: counts per key family, tags verified/failed, and the first
decoded message of each layer.
"""
import argparse, hashlib, hmac, json, struct, sys, threading, time

import zenoh

KINDS = ["sample", "link", "auxlink"]
LAYERS = ["physical", "auxiliary"]


def varint(b, i):
    """LEB128 unsigned varint at b[i:]; returns (value, next index)."""
    v, shift = 0, 0
    while True:
        byte = b[i]
        i += 1
        v |= (byte & 0x7F) << shift
        if byte < 0x80:
            return v, i
        shift += 7


def decode(b):
    if b[0] != 1:
        raise ValueError(f"wire version {b[0]}")
    i = 1
    kind, i = varint(b, i)
    layer, i = varint(b, i)
    frm, i = varint(b, i)
    to, i = varint(b, i)
    seq, i = varint(b, i)
    (t,) = struct.unpack_from("<d", b, i)
    i += 8
    sent_ns, i = varint(b, i)
    n, i = varint(b, i)
    values = list(struct.unpack_from(f"<{n}d", b, i))
    i += 8 * n
    tag = b[i : i + 32]
    if i + 32 != len(b):
        raise ValueError("length mismatch")
    return {
        "kind": KINDS[kind], "layer": LAYERS[layer], "from": frm, "to": to,
        "seq": seq, "t": t, "sent_ns": sent_ns, "values": values, "tag": tag.hex(),
    }


def link_key(master, run, from_layer, from_agent, to_layer, to_agent):
    chunk = lambda a: "all" if a == 0 else str(a)
    label = f"auxlayer/1/{run}/{from_layer}/{chunk(from_agent)}/{to_layer}/{chunk(to_agent)}"
    return hmac.new(master, label.encode(), hashlib.sha256).digest()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("endpoint")
    ap.add_argument("run")
    ap.add_argument("--key")
    ap.add_argument("--count", type=int, default=50)
    ap.add_argument("--timeout", type=float, default=20.0)
    a = ap.parse_args()
    master = bytes.fromhex(open(a.key).read().strip()) if a.key else None

    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([a.endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(conf)

    lock = threading.Lock()
    out = {"decoded": 0, "errors": 0, "families": {}, "verified": 0, "failed": 0, "first": {}}

    def on_sample(sample):
        key = str(sample.key_expr)
        family = key.split("/")[2]
        # The status (JSON), the start and the viewers' feed (postcard) are not envelopes.
        if family in ("status", "start", "feed"):
            return
        b = bytes(sample.payload.to_bytes())
        with lock:
            try:
                m = decode(b)
            except Exception:
                out["errors"] += 1
                return
            out["decoded"] += 1
            out["families"][family] = out["families"].get(family, 0) + 1
            out["first"].setdefault(m["layer"] + "/" + m["kind"], m)
            if master and m["kind"] == "sample":
                other = LAYERS[1 - LAYERS.index(m["layer"])]
                k = link_key(master, a.run, m["layer"], m["from"], other, 0)
                good = hmac.compare_digest(hmac.new(k, b[:-32], hashlib.sha256).digest(), b[-32:])
                out["verified" if good else "failed"] += 1

    sub = session.declare_subscriber(f"auxlayer/{a.run}/**", on_sample)
    t0 = time.time()
    while time.time() - t0 < a.timeout:
        with lock:
            if out["decoded"] >= a.count:
                break
        time.sleep(0.02)
    sub.undeclare()
    session.close()
    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    main()

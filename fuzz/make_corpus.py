#!/usr/bin/env python3
"""Writes libFuzzer seeds for fuzz_protocol from the JSON examples in proto-json/PROTOCOL.md: one
file per example (a leading chunk-size byte, then the line; declared attachments get zero bytes),
plus a few framing edge cases."""
import os
import re
import sys

src, out = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)
text = open(src).read()
blocks = re.findall(r"```json\n(.*?)```", text, re.S)
seeds = []
for b in blocks:
    line = b.strip().encode()
    m = re.search(rb'"attachment_bytes":\s*(\d+)', line)
    att = b"\0" * min(int(m.group(1)), 4096) if m else b""
    seeds.append(line + b"\n" + att)
seeds += [b"{not json\n", b"\r\n\n", b'{"id": 1, "method": "x", "attachment_bytes": -1}\n',
          b'{"id": 1, "method": "frame.points", "params": {}, "attachment_bytes": 12}\n' + b"\0" * 12,
          b"x" * 5000 + b"\n"]
for i, s in enumerate(seeds):
    for chunk in (255, 7):
        with open(os.path.join(out, "seed-%03d-%d" % (i, chunk)), "wb") as f:
            f.write(bytes([chunk]) + s)
print("fuzz corpus: %d seeds from %d protocol examples in %s" % (2 * len(seeds), len(blocks), out))

#!/usr/bin/python3
"""Validates faep/1 messages against proto-json/schemas/v1 (JSON Schema 2020-12).

  validate_messages.py --protocol PROTOCOL.md       every ```json example, against the schema named
                                                    in the <!-- schema: FILE#POINTER --> line above it
  validate_messages.py --recording FILE [FILE...]   every line of session recordings
                                                    (format faep-recording/2 or /1, see PROTOCOL.md)
  validate_messages.py --transcript FILE [FILE...]  the server's messages in a client transcript

Exit status 0 when everything validates; the failures are listed otherwise.
"""
import argparse
import base64
import json
import os
import re
import sys

import jsonschema

HERE = os.path.dirname(os.path.abspath(__file__))
SCHEMA_DIR = os.path.join(HERE, "..", "schemas", "v1")
BASE = "https://faep.dev/schemas/v1/"


def load_store():
    store = {}
    for name in sorted(os.listdir(SCHEMA_DIR)):
        if name.endswith(".json"):
            with open(os.path.join(SCHEMA_DIR, name)) as f:
                schema = json.load(f)
            jsonschema.Draft202012Validator.check_schema(schema)
            store[schema["$id"]] = schema
    return store


class Checker:
    def __init__(self):
        self.store = load_store()
        self.failures = 0
        self.checked = 0

    def validate(self, instance, ref, where, quiet=False):
        file, _, pointer = ref.partition("#")
        schema = self.store.get(BASE + file)
        if schema is None:
            print("%s: no schema file %s" % (where, file))
            self.failures += 1
            return
        resolver = jsonschema.RefResolver(base_uri=BASE + file, referrer=schema, store=self.store)
        target = {"$ref": BASE + file + ("#" + pointer if pointer else "")}
        validator = jsonschema.Draft202012Validator(target, resolver=resolver)
        errors = sorted(validator.iter_errors(instance), key=lambda e: list(e.path))
        self.checked += 1
        for e in [] if quiet else errors[:3]:
            print("%s: %s: %s at %s" % (where, ref, e.message[:300], "/".join(str(p) for p in e.path)))
        if errors:
            self.failures += 1

    def protocol(self, path):
        text = open(path).read()
        # "<!-- schema: invalid FILE#POINTER -->": an example of a wrong request, which must not validate.
        blocks = re.findall(r"(<!--\s*schema:\s*(invalid\s+)?(\S+)\s*-->\s*)?```json\n(.*?)```", text, re.S)
        for i, (_, invalid, ref, body) in enumerate(blocks):
            where = "%s example %d" % (os.path.basename(path), i + 1)
            if not ref:
                print("%s: no <!-- schema: ... --> line above it" % where)
                self.failures += 1
                continue
            try:
                instance = json.loads(body)
            except ValueError as e:
                print("%s: not JSON: %s" % (where, e))
                self.failures += 1
                continue
            if invalid:
                before = self.failures
                self.validate(instance, ref, where, quiet=True)
                if self.failures == before:
                    print("%s: marked invalid but validates against %s" % (where, ref))
                    self.failures += 1
                else:
                    self.failures = before
                continue
            self.validate(instance, ref, where)

    def recording(self, path, outgoing_only=False):
        methods = {}  # request id -> method, for replies
        with open(path) as f:
            for n, line in enumerate(f, 1):
                if not line.strip():
                    continue
                where = "%s:%d" % (os.path.basename(path), n)
                rec = json.loads(line)
                self.validate(rec, "recording.json", where)
                if "format" in rec:
                    continue
                for key in ("attachment_b64", "attachment_zstd_b64"):
                    if key in rec:
                        raw = base64.b64decode(rec[key], validate=True)
                        if key == "attachment_zstd_b64" and raw[:4] != b"\x28\xb5\x2f\xfd":
                            raise SystemExit("%s: attachment_zstd_b64 is not a zstd frame" % where)
                msg = rec["msg"]
                ref = message_schema(msg, rec["dir"], methods)
                if not (outgoing_only and rec["dir"] == "in"):
                    self.validate(msg, ref, where)


def message_schema(msg, direction, methods):
    method = msg.get("method")
    if direction == "in":
        if "id" in msg:
            methods[json.dumps(msg["id"])] = method
            return method + ".json#/$defs/request"
        return method + ".json#/$defs/notification"
    if method == "hello":
        return "hello.json#/$defs/server"
    if method is not None:
        return method + ".json"
    if "error" in msg:
        return "error.json"
    req = methods.get(json.dumps(msg.get("id")))
    return (req or "unknown") + ".json#/$defs/response"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--protocol", help="PROTOCOL.md")
    ap.add_argument("--recording", nargs="*", default=[], help="recordings (NDJSON)")
    ap.add_argument("--transcript", nargs="*", default=[],
                    help="client transcripts in recording format: only the server's messages are checked "
                         "(tests send invalid requests on purpose)")
    args = ap.parse_args()
    c = Checker()
    if args.protocol:
        c.protocol(args.protocol)
    for path in args.recording:
        c.recording(path)
    for path in args.transcript:
        c.recording(path, outgoing_only=True)
    print("validated %d messages, %d failures" % (c.checked, c.failures))
    return 1 if c.failures or c.checked == 0 else 0


if __name__ == "__main__":
    sys.exit(main())

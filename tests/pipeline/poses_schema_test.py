#!/usr/bin/python3
"""hmc-track's real output against docs/schema/poses.schema.json: a 20-frame procedural
recording from hmc-synth, tracked with --replay and --publish to a socket of this test; every
poses.jsonl line and every datagram must validate, and the datagrams must be the lines. The
schema must also reject damaged records (else a schema that accepts anything would pass), and
docs/examples/receive_poses.py must print the datagrams it is sent.

Usage: poses_schema_test.py HMC_SYNTH HMC_TRACK SOURCE_DIR (Debian's python3-jsonschema)."""
import copy
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading

import jsonschema

FRAMES = 20


def fail(message):
    print("FAIL: " + message, file=sys.stderr)
    sys.exit(1)


def run(cmd, what):
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if done.returncode != 0:
        fail(f"{what} exited with {done.returncode}: {' '.join(cmd)}\n{done.stdout}")
    return done.stdout


def errors_of(validator, record):
    return [e.message for e in validator.iter_errors(record)]


def check_schema_rejects_damage(validator, good):
    """A removed field, a mistyped one, a wrong length and an unknown status all fail."""
    damaged = {}
    for name, damage in {
        "status removed": lambda r: r.pop("status"),
        "seq as a string": lambda r: r.__setitem__("seq", str(r["seq"])),
        "head with two numbers": lambda r: r["joints"]["head"].pop(),
        "a joint missing": lambda r: r["joints"].pop("wrist_r"),
        "state of 13 numbers": lambda r: r["state"].pop(),
        "unknown status": lambda r: r.__setitem__("status", "dancing"),
        "spread negative": lambda r: r["spread"].__setitem__("head", -0.1),
        "a misspelt extra key": lambda r: r.__setitem__("tilit", 0.0),
    }.items():
        record = copy.deepcopy(good)
        damage(record)
        damaged[name] = record
    for name, record in damaged.items():
        if not errors_of(validator, record):
            fail(f"the schema accepts a record with {name}: {json.dumps(record)}")
    # Non-finite numbers are written as null: those records are valid.
    record = copy.deepcopy(good)
    record["ess"] = None
    record["joints"]["head"][1] = None
    if errors_of(validator, record):
        fail("the schema rejects null (non-finite) numbers: " + "; ".join(errors_of(validator, record)))


def check_example(source_dir, records):
    """Sends the records to receive_poses.py and checks what it prints."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()  # the example binds it; a race with another process is unlikely on loopback
    example = os.path.join(source_dir, "docs", "examples", "receive_poses.py")
    proc = subprocess.Popen([sys.executable, example, str(port), str(len(records))],
                            stdout=subprocess.PIPE, text=True)
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout))
    reader.start()
    # The example may not have bound yet: resend until it has printed every record.
    for _ in range(100):
        for r in records[len(lines):]:
            sender.sendto(json.dumps(r).encode(), ("127.0.0.1", port))
        reader.join(timeout=0.1)
        if not reader.is_alive():
            break
    if reader.is_alive():
        proc.kill()
        fail(f"receive_poses.py printed {len(lines)} of {len(records)} records")
    proc.wait()
    first = lines[0].split(" ", 2)
    if int(first[0]) != records[0]["seq"] or first[1] != records[0]["status"] or \
            json.loads(first[2]) != records[0]["joints"]["head"]:
        fail(f"receive_poses.py printed '{lines[0].strip()}' for {json.dumps(records[0])}")


def main():
    synth, track, source_dir = sys.argv[1:4]
    with open(os.path.join(source_dir, "docs", "schema", "poses.schema.json")) as f:
        schema = json.load(f)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)

    tmp = tempfile.mkdtemp(prefix="hmc_poses_schema_")
    recording = os.path.join(tmp, "rec")
    run([synth, "--procedural", "wave", "--frames", str(FRAMES), "--seed", "3", "--out",
         recording], "hmc-synth")

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.5)
    datagrams = []
    stop = threading.Event()

    def receive():
        while not stop.is_set():
            try:
                datagrams.append(sock.recv(65536))
            except socket.timeout:
                pass

    receiver = threading.Thread(target=receive)
    receiver.start()
    out = os.path.join(tmp, "out")
    try:
        run([track, "--config", os.path.join(source_dir, "config", "default.yaml"), "--replay",
             recording, "--out", out, "--threads", "2", "--publish",
             f"udp://127.0.0.1:{sock.getsockname()[1]}"], "hmc-track")
    finally:
        stop.set()  # the receiver drains what is queued before its next timeout
        receiver.join()

    with open(os.path.join(out, "poses.jsonl")) as f:
        lines = [line for line in f.read().splitlines() if line]
    if len(lines) != FRAMES:
        fail(f"poses.jsonl holds {len(lines)} lines for a {FRAMES}-frame recording")
    records = []
    for where, texts in (("poses.jsonl line", lines),
                         ("datagram", [d.decode() for d in datagrams])):
        for i, text in enumerate(texts):
            record = json.loads(text)
            problems = errors_of(validator, record)
            if problems:
                fail(f"{where} {i + 1} breaks the schema: {'; '.join(problems)}\n{text}")
            if where == "poses.jsonl line":
                records.append(record)
    # Loopback does not lose or reorder 20 small datagrams.
    if [json.loads(d) for d in datagrams] != records:
        fail(f"the {len(datagrams)} datagrams are not the {len(lines)} lines of poses.jsonl")
    check_schema_rejects_damage(validator, records[-1])
    check_example(source_dir, records)
    shutil.rmtree(tmp)  # kept when a check fails, to look at
    print(f"ok: {len(lines)} poses.jsonl lines and {len(datagrams)} datagrams validate "
          f"(last status {records[-1]['status']}); damaged records are rejected")


if __name__ == "__main__":
    main()

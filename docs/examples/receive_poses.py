#!/usr/bin/env python3
"""Prints seq, status and head position (metres in W) of hmc-track's pose datagrams
(hmc-track --publish udp://THIS_HOST:PORT; fields: docs/schema/poses.schema.json).
Usage: receive_poses.py [PORT [COUNT]]; without COUNT it runs until interrupted."""
import json, socket, sys

port = int(sys.argv[1]) if len(sys.argv) > 1 else 9870
count = int(sys.argv[2]) if len(sys.argv) > 2 else -1
sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
sock.bind(("", port))
while count != 0:
    pose = json.loads(sock.recv(65536))  # one datagram is one whole JSON object
    print(pose["seq"], pose["status"], pose["joints"]["head"], flush=True)
    count -= 1

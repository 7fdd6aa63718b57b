"""The labelling server under N silent connections: threads held, and what a real request gets.

    PYTHONPATH=. python bench/label_server_slow_clients.py 500

Each silent client sends the start of a request line and then nothing (as the hostile probe of
issue 26 did with 2,000). Printed: the extra threads held after 2 s, the status and latency of
a real request made meanwhile, and the extra threads once the read timeout (10 s) has passed.
The first line names the checkout measured; run it with ``PYTHONPATH`` set to another
checkout to compare versions.
"""

import http.client
import socket
import sys
import tempfile
import threading
import time
from pathlib import Path

import oracles
from oracles import LabelStore
from oracles.human import serve
from oracles.human.app import TOKEN_HEADER

n = int(sys.argv[1]) if len(sys.argv) > 1 else 500
with tempfile.TemporaryDirectory() as folder, LabelStore(Path(folder) / "l.sqlite") as store:
    server = serve(store, port=0)
    port = server.server.server_port
    base = threading.active_count()
    silent = []
    for _ in range(n):
        s = socket.create_connection(("127.0.0.1", port))
        s.sendall(b"GET /hi")
        silent.append(s)
    time.sleep(2)
    held = threading.active_count() - base
    start = time.monotonic()
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    conn.request("GET", "/api/next", headers={TOKEN_HEADER: server.token})
    status = conn.getresponse().status
    print(f"{Path(oracles.__file__).parents[1]}: {n} silent connections hold {held} extra "
          f"threads after 2 s; a real request got {status} in {time.monotonic() - start:.2f} s")
    time.sleep(12)
    print(f"after 14 s: {threading.active_count() - base} extra threads")
    for s in silent:
        s.close()
    server.shutdown()

"""A worker stopped while it sends a result to the parent finishes sending it first.

The pool's parent stops its workers with SIGTERM (``RigPool.close(stop=True)``). A worker that ended
half-way through a result left the parent's reader thread waiting for the rest for ever (the pipe
stays open, the parent holding its write end too), and the interpreter's exit with it. Here a real
process sends a large message through a pipe with the worker's SIGTERM handler installed and is
stopped while the message is half-way out; the message must arrive whole and the process must end."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from multiprocessing.connection import Connection

_SENDER = """
import signal, sys, time
from multiprocessing.connection import Connection
from kcengine.run import pool
signal.signal(signal.SIGTERM, pool._on_sigterm)
conn = Connection(int(sys.argv[1]), readable=False)
print("ready", flush=True)
conn.send_bytes(b"x" * int(sys.argv[2]))
time.sleep(60)  # idle afterwards: the stop (deferred until the message was out) ends it here
"""

SIZE = 8_000_000  # far more than a pipe holds: the sender blocks half-way until the reader reads


def test_a_worker_stopped_mid_send_finishes_the_message_then_ends():
    r, w = os.pipe()
    child = subprocess.Popen([sys.executable, "-c", _SENDER, str(w), str(SIZE)], pass_fds=(w,),
                             stdout=subprocess.PIPE, text=True)
    os.close(w)  # a message cut short is then an EOFError here, not a wait for ever
    reader = Connection(r, writable=False)
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(0.5)  # the header and the first 64 kB are in the pipe; the sender waits in write()
        child.send_signal(signal.SIGTERM)
        time.sleep(0.2)
        message = reader.recv_bytes()
        assert len(message) == SIZE and message.count(b"x") == SIZE
        assert child.wait(timeout=20) == 0  # stopped once the message was out (os._exit(0))
    finally:
        reader.close()
        if child.poll() is None:
            child.kill()
            child.wait()


def test_a_stopped_worker_whose_result_nobody_reads_ends_after_the_grace():
    """When the parent no longer reads (its pool broke as another worker ended), the worker does not
    wait for ever to finish sending: it ends after the grace (pool._SEND_GRACE_S), and nobody waits
    for the rest of its message."""
    from kcengine.run import pool

    r, w = os.pipe()
    child = subprocess.Popen([sys.executable, "-c", _SENDER, str(w), str(SIZE)], pass_fds=(w,),
                             stdout=subprocess.PIPE, text=True)
    os.close(w)
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(0.5)  # blocked in write(): the pipe is full and nobody reads it
        start = time.monotonic()
        child.send_signal(signal.SIGTERM)
        assert child.wait(timeout=pool._SEND_GRACE_S + 10) == 0
        assert time.monotonic() - start >= pool._SEND_GRACE_S - 0.2  # it did wait for its message first
    finally:
        os.close(r)
        if child.poll() is None:
            child.kill()
            child.wait()

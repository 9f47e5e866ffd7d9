"""posetreed on the tiny index for the Python client's tests (paths from the environment that
ctest sets: POSETREED, POSETREE_CLI, POSETREE_BUILD_CLI, POSETREE_TEST_INDEX), and on the index of
the same library with levels (POSETREE_LEVELS_INDEX)."""
import os
import subprocess
import tempfile
import time

import pytest


@pytest.fixture(scope="session")
def tools():
    return {k: os.environ[k] for k in ("POSETREED", "POSETREE_CLI", "POSETREE_BUILD_CLI",
                                       "POSETREE_TEST_INDEX", "POSETREE_LEVELS_INDEX",
                                       "POSETREE_SOURCE_DIR")}


@pytest.fixture(scope="session")
def endpoint(tools):
    yield from serve(tools, tools["POSETREE_TEST_INDEX"])


@pytest.fixture(scope="session")
def levels_endpoint(tools):
    yield from serve(tools, tools["POSETREE_LEVELS_INDEX"])


def serve(tools, index, extra=()):
    """posetreed on `index` at a free loopback port (and `extra` arguments): yields its
    endpoint."""
    with tempfile.TemporaryDirectory() as work:
        ready = os.path.join(work, "endpoint")
        daemon = subprocess.Popen([tools["POSETREED"], "--index", index,
                                   "--bind", "tcp://127.0.0.1:*", "--ready-file", ready,
                                   *extra],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        try:
            for _ in range(200):
                if os.path.exists(ready) and os.path.getsize(ready) > 0:
                    break
                if daemon.poll() is not None:
                    raise RuntimeError("posetreed exited: " + daemon.stderr.read().decode())
                time.sleep(0.05)
            with open(ready) as f:
                yield f.read().strip()
        finally:
            daemon.terminate()
            daemon.wait(timeout=10)

"""posetree: a Python client for the posetreed daemon (ZeroMQ + the FlatBuffers protocol).

    import posetree
    with posetree.Client("tcp://127.0.0.1:5730", timeout_ms=5000) as c:
        knn = c.knn(frame=("01_01", 40), k=5)   # numpy arrays: knn.clips, knn.frames, ...

posetree.protocol is generated from protocol/posetree.fbs by `flatc --python` at build time.
"""
from posetree.client import (Client, Knn, PosetreeError, PosetreeTimeout, Recluster, Region,
                             STATUS_NAMES)

__all__ = ["Client", "Knn", "PosetreeError", "PosetreeTimeout", "Recluster", "Region",
           "STATUS_NAMES"]

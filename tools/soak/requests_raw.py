"""Finished request buffers for scripts that drive posetreed with raw ZeroMQ sockets (hostile
peers, soak), built with the Python client's wire module (PYTHONPATH=BUILD/python)."""
from posetree import wire

_SCOPE_LIBRARY = 0


def _finish(request_id, body):
    body_type, build = body
    b = wire.new_builder()
    return wire.finish(b, request_id, 0, body_type, build(b))


def info_request(request_id):
    return _finish(request_id, wire.empty_body("info"))


def tree_request(request_id):
    return _finish(request_id, wire.tree_request(None))


def knn_request(request_id, clip, frame, k=30):
    return _finish(request_id, wire.knn(("frame", (clip, frame)), k, _SCOPE_LIBRARY, [], [], -1,
                                        False))

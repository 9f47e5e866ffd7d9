"""posetree.Client: one DEALER socket to posetreed, one request at a time, a timeout on each."""
import json
import time
from dataclasses import dataclass

import numpy as np
import zmq

from posetree import wire
from posetree.curve_keys import read_key_file
from posetree.errors import STATUS_NAMES, PosetreeError, PosetreeTimeout
from posetree.protocol import (CenterViewResponse, ClipResponse, InfoResponse, KnnResponse,
                               PosesResponse, ReclusterResponse, RegionResponse, Response,
                               ResponseBody, StatsResponse, TreeResponse)

__all__ = ["Client", "Knn", "PosetreeError", "PosetreeTimeout", "Recluster", "Region",
           "STATUS_NAMES"]

DEFAULT_ENDPOINT = "tcp://127.0.0.1:5730"
_SCOPES = {"library": 0, "region": 1, "motions": 2}
_MIRRORING = {"both": 0, "unmirrored": 1, "mirrored": 2}


@dataclass
class Knn:
    """Nearest frames, best first: clips, frames (uint32) and squared ELS distances (float32)."""
    clips: np.ndarray
    frames: np.ndarray
    distances: np.ndarray
    candidates: int
    query_code: np.ndarray
    mirrored: np.ndarray = None  # per match, whether its clip is a mirror (--mirror)


@dataclass
class Region:
    """Segments (structured: clip, start, end, centre) below tree nodes, and their exemplars."""
    segments: np.ndarray
    exemplars: np.ndarray
    total_segments: int
    total_frames: int


@dataclass
class Recluster:
    """AP over motions: motions (structured clip, frame), labels, each cluster's exemplar."""
    motions: np.ndarray
    labels: np.ndarray
    exemplars: np.ndarray
    iterations: int
    converged: bool
    preference: float


def _table(response, cls):
    body = response.Body()
    out = cls()
    out.Init(body.Bytes, body.Pos)
    return out


class Client:
    """A connection to posetreed. Every call raises PosetreeError (the daemon's status and
    message) or PosetreeTimeout (no reply within timeout_ms); clips are indices or names.
    With curve_server_public (the daemon's .pub file) and curve_key (this client's key-pair
    file, both from `posetree keygen`) the connection uses CURVE: encrypted, and answered only
    when the daemon lists this client's public key."""

    def __init__(self, endpoint=DEFAULT_ENDPOINT, timeout_ms=10000, context=None,
                 curve_server_public=None, curve_key=None):
        self.endpoint = endpoint
        self.timeout_ms = int(timeout_ms)
        self._curve = None
        if curve_server_public is not None or curve_key is not None:
            if curve_server_public is None or curve_key is None:
                raise ValueError("curve_server_public and curve_key go together")
            server_public, _ = read_key_file(curve_server_public)
            public, secret = read_key_file(curve_key, need_secret=True)
            self._curve = (server_public, public, secret)
        self._context = context or zmq.Context.instance()
        self._socket = None
        self._next_id = 1
        self._clip_names = None
        self._connect()

    def close(self):
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _connect(self):
        # Lazy Pirate, as the C++ client: a fresh socket after any timeout, so a late reply is
        # never read as the next request's; no queueing towards a daemon that is not there.
        self.close()
        s = self._context.socket(zmq.DEALER)
        s.setsockopt(zmq.LINGER, 0)
        s.setsockopt(zmq.IMMEDIATE, 1)
        s.setsockopt(zmq.SNDTIMEO, max(self.timeout_ms, 0))
        if self._curve is not None:
            s.curve_serverkey, s.curve_publickey, s.curve_secretkey = (
                k.encode("ascii") for k in self._curve)
        s.connect(self.endpoint)
        self._socket = s

    def _call(self, request, expect):
        body_type, build = request
        request_id = self._next_id
        self._next_id += 1
        b = wire.new_builder()
        payload = wire.finish(b, request_id, self.timeout_ms, body_type, build(b))
        deadline = time.monotonic() + self.timeout_ms / 1000.0
        try:
            self._socket.send_multipart([b"", payload])
        except zmq.Again:
            self._connect()
            raise PosetreeTimeout("no daemon reachable at %s within %d ms (the request was not "
                                  "sent; or the daemon %s)" %
                                  (self.endpoint, self.timeout_ms,
                                   "refused this client's CURVE key" if self._curve
                                   else "requires CURVE keys")) from None
        while True:
            left = deadline - time.monotonic()
            if left <= 0 or not self._socket.poll(max(1, int(left * 1000)), zmq.POLLIN):
                if time.monotonic() < deadline:
                    continue
                self._connect()
                raise PosetreeTimeout("no reply from %s within %d ms" %
                                      (self.endpoint, self.timeout_ms))
            frames = self._socket.recv_multipart()
            data = frames[-1]
            if len(data) < 8 or data[4:8] != wire.RESPONSE_IDENTIFIER:
                raise PosetreeError(7, "the reply (%d bytes) is not a posetree response" %
                                    len(data))
            response = Response.Response.GetRootAs(data, 0)
            if response.Id() not in (request_id, 0):
                continue  # an earlier request's late reply
            if response.Status() != 0:
                raise PosetreeError(response.Status(), wire.text(response.Message()))
            if response.BodyType() != expect:
                raise PosetreeError(7, "the reply's body is type %d, not %d" %
                                    (response.BodyType(), expect))
            return response

    # ---- clips by name ----

    def clip_index(self, clip):
        """A clip given by index or by name, as its index."""
        if isinstance(clip, (int, np.integer)):
            return int(clip)
        if self._clip_names is None:
            self._clip_names = [c["name"] for c in self.info()["clips"]]
        try:
            return self._clip_names.index(clip)
        except ValueError:
            raise PosetreeError(4, "no clip %r in this index" % (clip,)) from None

    def clip_name(self, index):
        if self._clip_names is None:
            self._clip_names = [c["name"] for c in self.info()["clips"]]
        return self._clip_names[index]

    def _refs(self, refs):
        return [(self.clip_index(c), int(f)) for c, f in refs]

    # ---- requests ----

    def info(self):
        """The index: counts, fps, encoder window, metadata and limits (parsed), the clips."""
        r = _table(self._call(wire.empty_body("info"), ResponseBody.ResponseBody.InfoResponse),
                   InfoResponse.InfoResponse)
        clips = []
        for i in range(r.ClipsLength()):
            c = r.Clips(i)
            clips.append({"name": wire.text(c.Name()), "source": wire.text(c.Source()),
                          "first_frame": c.FirstFrame(), "frame_count": c.FrameCount(),
                          "tags": [wire.text(c.Tags(t)) for t in range(c.TagsLength())],
                          "mirrored": c.Mirrored(), "mirror": c.Mirror()})
        self._clip_names = [c["name"] for c in clips]
        return {"protocol_version": r.ProtocolVersion(), "build_id": wire.text(r.BuildId()),
                "metadata": json.loads(wire.text(r.MetadataJson()) or "{}"),
                "frame_count": r.FrameCount(), "exemplar_count": r.ExemplarCount(),
                "fps": r.Fps(), "has_codes": r.HasCodes(), "code_dimension": r.CodeDimension(),
                "window_frames": r.WindowFrames(), "clips": clips,
                "tags": [wire.text(r.Tags(t)) for t in range(r.TagsLength())],
                "limits": json.loads(wire.text(r.LimitsJson()) or "{}")}

    def tree(self, tree=None):
        """The tree (tree=None: the top one; (level, node): that exemplar's members' tree):
        edges (E x 2 int32), leaf_exemplars (clip, frame), layout (N x 2), parent, and per
        leaf its level's index (leaf_nodes), members one level down and frames below."""
        r = _table(self._call(wire.tree_request(tree), ResponseBody.ResponseBody.TreeResponse),
                   TreeResponse.TreeResponse)
        return {"leaf_count": r.LeafCount(), "node_count": r.NodeCount(), "root": r.Root(),
                "edges": wire.vector(r, 2, wire.EDGE).view("<i4").reshape(-1, 2),
                "leaf_exemplars": wire.vector(r, 3, wire.FRAME_REF),
                "layout": wire.vector(r, 4, wire.POINT).view("<f4").reshape(-1, 2),
                "parent": wire.vector(r, 6, "<i4"),
                "leaf_level": r.LeafLevel(),
                "leaf_nodes": wire.vector(r, 9, "<u4"),
                "leaf_members": wire.vector(r, 10, "<u4"),
                "leaf_frames": wire.vector(r, 11, "<u8")}

    def center_view(self, exemplar, tree=None):
        """Every leaf's edge count from leaf `exemplar` of the tree (uint16 array) and the
        largest; tree as in tree()."""
        r = _table(self._call(wire.center_view(exemplar, tree),
                              ResponseBody.ResponseBody.CenterViewResponse),
                   CenterViewResponse.CenterViewResponse)
        return wire.vector(r, 1, "<u2"), r.MaxEdgeCount()

    def _allowed(self, include_tags, exclude_tags, exclude_ranges, mirroring="both"):
        """A filter's parts, with the ranges' clips as indices and mirroring as its value."""
        ranges = [(self.clip_index(c), int(s), int(e)) for c, s, e in exclude_ranges or ()]
        if mirroring not in _MIRRORING:
            raise ValueError("mirroring must be one of " + ", ".join(_MIRRORING))
        return (list(include_tags or ()), list(exclude_tags or ()), ranges,
                _MIRRORING[mirroring])

    def region(self, nodes, min_length=1, limit=10000, tree=None, include_tags=(),
               exclude_tags=(), exclude_ranges=(), mirroring="both"):
        """Segments of every frame below `nodes` of the tree (tree as in tree()); with a filter
        (clips with every include tag and none of the exclude tags, less the ranges
        [(clip, start, end)], mirroring "both", "unmirrored" or "mirrored"), only their allowed
        frames."""
        allowed = self._allowed(include_tags, exclude_tags, exclude_ranges, mirroring)
        r = _table(self._call(wire.region(nodes, min_length, limit, tree, allowed),
                              ResponseBody.ResponseBody.RegionResponse),
                   RegionResponse.RegionResponse)
        return Region(wire.vector(r, 0, wire.SEGMENT), wire.vector(r, 3, "<i4"),
                      r.TotalSegments(), r.TotalFrames())

    def knn(self, frame=None, code=None, window=None, fps=30.0, k=10, region=None,
            motions=None, min_gap=-1, exact=False, include_tags=(), exclude_tags=(),
            exclude_ranges=(), mirroring="both"):
        """Nearest frames to one of: frame=(clip, frame), code=floats, or window=positions
        (frames x 16 x 3, Y up, at `fps`); within region=nodes or motions=[(clip, frame)], and
        only the frames a filter allows (as in region(); then always exactly)."""
        allowed = self._allowed(include_tags, exclude_tags, exclude_ranges)
        given = [q for q in (frame, code, window) if q is not None]
        if len(given) != 1:
            raise ValueError("knn needs exactly one of frame, code, window")
        if frame is not None:
            query = ("frame", (self.clip_index(frame[0]), int(frame[1])))
        elif code is not None:
            query = ("code", np.asarray(code, dtype=np.float32))
        else:
            query = ("window", (np.asarray(window, dtype=np.float32), fps))
        scope = _SCOPES["motions" if motions else "region" if region else "library"]
        r = _table(self._call(wire.knn(query, k, scope, list(region or []),
                                       self._refs(motions or []), min_gap, exact, allowed),
                              ResponseBody.ResponseBody.KnnResponse),
                   KnnResponse.KnnResponse)
        m = wire.vector(r, 0, wire.MATCH)
        mirrored = wire.vector(r, 3, "u1").astype(bool)
        return Knn(m["clip"].copy(), m["frame"].copy(), m["distance"].copy(), r.Candidates(),
                   wire.vector(r, 2, "<f4"),
                   mirrored if len(mirrored) == len(m) else np.zeros(len(m), bool))

    def recluster(self, motions=None, region=None, min_length=1, preference_factor=1.0,
                  preference=None, damping=0.5, max_iter=200, convergence_iter=15,
                  include_tags=(), exclude_tags=(), exclude_ranges=(), mirroring="both"):
        """Affinity Propagation over motions=[(clip, frame)] or a region's segment centres,
        only those a filter allows (as in region())."""
        allowed = self._allowed(include_tags, exclude_tags, exclude_ranges, mirroring)
        r = _table(self._call(wire.recluster(self._refs(motions or []), list(region or []),
                                             min_length, preference_factor, preference, damping,
                                             max_iter, convergence_iter, allowed),
                              ResponseBody.ResponseBody.ReclusterResponse),
                   ReclusterResponse.ReclusterResponse)
        exemplars = np.array([r.Clusters(i).Exemplar() for i in range(r.ClustersLength())],
                             dtype=np.uint32)
        return Recluster(wire.vector(r, 0, wire.FRAME_REF), wire.vector(r, 1, "<u4"), exemplars,
                         r.Iterations(), r.Converged(), r.Preference())

    def poses(self, frames):
        """16-joint positions of frames=[(clip, frame)], as an n x 16 x 3 float32 array."""
        r = _table(self._call(wire.poses(self._refs(frames)),
                              ResponseBody.ResponseBody.PosesResponse),
                   PosesResponse.PosesResponse)
        return wire.vector(r, 0, "<f4").reshape(-1, 16, 3)

    def clip(self, clip, start=0, count=None):
        """Positions of a run of a clip's frames (frames x 16 x 3 float32) and its fps."""
        r = _table(self._call(wire.clip(self.clip_index(clip), start,
                                        0xFFFFFFFF if count is None else count),
                              ResponseBody.ResponseBody.ClipResponse),
                   ClipResponse.ClipResponse)
        return wire.vector(r, 3, "<f4").reshape(-1, 16, 3), r.Fps()

    def stats(self):
        """The daemon's counters and per-request-type latencies."""
        r = _table(self._call(wire.empty_body("stats"), ResponseBody.ResponseBody.StatsResponse),
                   StatsResponse.StatsResponse)
        requests = {}
        for i in range(r.RequestsLength()):
            s = r.Requests(i)
            requests[wire.text(s.Type())] = {"served": s.Served(), "errors": s.Errors(),
                                             "p50_us": s.P50Us(), "p99_us": s.P99Us(),
                                             "p999_us": s.P999Us()}
        return {"uptime_s": r.UptimeS(), "requests": requests, "reloads": r.Reloads(),
                "rss_kib": r.RssKib(), "busy": r.Busy(), "expired": r.Expired(),
                "dropped_replies": r.DroppedReplies(), "connections": r.Connections(),
                "refused_connections": r.RefusedConnections(), "refused_auth": r.RefusedAuth(),
                "queued_reply_bytes": r.QueuedReplyBytes(),
                "refused_reply_bytes": r.RefusedReplyBytes(),
                "disconnected_peers": r.DisconnectedPeers()}

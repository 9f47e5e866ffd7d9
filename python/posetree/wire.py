"""FlatBuffers in and out: requests built with the generated posetree.protocol builders, and
response vectors read straight into numpy arrays (no per-element Python objects)."""
import flatbuffers
import numpy as np

from posetree.protocol import (CenterViewRequest, TreeRef, ClipRequest, CodeQuery, Filter,
                               FrameQuery, FrameRange, FrameRef, InfoRequest, KnnQuery, KnnRequest, PosesRequest, ReclusterRequest,
                               RegionRequest, Request, RequestBody, StatsRequest, TreeRequest,
                               WindowQuery)

REQUEST_IDENTIFIER = b"PTQ1"
RESPONSE_IDENTIFIER = b"PTR1"
PROTOCOL_VERSION = 1

MATCH = np.dtype([("clip", "<u4"), ("frame", "<u4"), ("distance", "<f4")])
SEGMENT = np.dtype([("clip", "<u4"), ("start", "<u4"), ("end", "<u4"), ("centre", "<u4")])
FRAME_REF = np.dtype([("clip", "<u4"), ("frame", "<u4")])
EDGE = np.dtype([("a", "<i4"), ("b", "<i4")])
POINT = np.dtype([("x", "<f4"), ("y", "<f4")])


def vector(obj, field_id, dtype):
    """Field `field_id` of a generated table (a vector of scalars or structs) as a numpy copy."""
    tab = obj._tab
    o = tab.Offset(4 + 2 * field_id)
    if o == 0:
        return np.zeros(0, dtype)
    return np.frombuffer(tab.Bytes, dtype=dtype, count=tab.VectorLen(o),
                         offset=tab.Vector(o)).copy()


def text(value):
    return value.decode("utf-8") if value is not None else ""


def _ints(b, values):
    return b.CreateNumpyVector(np.ascontiguousarray(values, dtype="<i4"))


def _floats(b, values):
    return b.CreateNumpyVector(np.ascontiguousarray(values, dtype="<f4").ravel())


def _frame_refs(b, start_vector, refs):
    start_vector(b, len(refs))
    for clip, frame in reversed(refs):
        FrameRef.CreateFrameRef(b, int(clip), int(frame))
    return b.EndVector()


def _strings(b, start_vector, values):
    offsets = [b.CreateString(str(v)) for v in values]
    start_vector(b, len(offsets))
    for o in reversed(offsets):
        b.PrependUOffsetTRelative(o)
    return b.EndVector()


def _filter(b, allowed):
    """A Filter of (include_tags, exclude_tags, excluded_ranges [(clip, start, end)][, mirroring]),
    or None when it allows everything; built before the table that holds it."""
    include, exclude, ranges = allowed[:3]
    mirroring = allowed[3] if len(allowed) > 3 else 0
    if not (include or exclude or ranges or mirroring):
        return None
    inc = _strings(b, Filter.StartIncludeTagsVector, include)
    exc = _strings(b, Filter.StartExcludeTagsVector, exclude)
    Filter.StartExcludedRangesVector(b, len(ranges))
    for clip, start, end in reversed(ranges):
        FrameRange.CreateFrameRange(b, int(clip), int(start), int(end))
    rng = b.EndVector()
    Filter.Start(b)
    Filter.AddIncludeTags(b, inc)
    Filter.AddExcludeTags(b, exc)
    Filter.AddExcludedRanges(b, rng)
    Filter.AddMirroring(b, mirroring)
    return Filter.End(b)


def finish(b, request_id, timeout_ms, body_type, body):
    """The Request around `body`, finished with the protocol's identifier; its bytes."""
    Request.Start(b)
    Request.AddId(b, request_id)
    Request.AddVersion(b, PROTOCOL_VERSION)
    Request.AddBodyType(b, body_type)
    Request.AddBody(b, body)
    Request.AddTimeoutMs(b, max(int(timeout_ms), 0))
    b.Finish(Request.End(b), file_identifier=REQUEST_IDENTIFIER)
    return bytes(b.Output())


def empty_body(kind):
    """Info, Tree and Stats: (body type, a builder function)."""
    module, body_type = {
        "info": (InfoRequest, RequestBody.RequestBody.InfoRequest),
        "tree": (TreeRequest, RequestBody.RequestBody.TreeRequest),
        "stats": (StatsRequest, RequestBody.RequestBody.StatsRequest),
    }[kind]

    def build(b):
        module.Start(b)
        return module.End(b)
    return body_type, build


def _tree_ref(b, tree):
    """A TreeRef struct for (level, node), built inline: call right before its Add."""
    return TreeRef.CreateTreeRef(b, int(tree[0]), int(tree[1]))


def tree_request(tree):
    """Tree of the hierarchy: the top tree (None) or (level, node)."""
    def build(b):
        TreeRequest.Start(b)
        if tree is not None:
            TreeRequest.AddTree(b, _tree_ref(b, tree))
        return TreeRequest.End(b)
    return RequestBody.RequestBody.TreeRequest, build


def center_view(exemplar, tree=None):
    def build(b):
        CenterViewRequest.Start(b)
        CenterViewRequest.AddExemplar(b, int(exemplar))
        if tree is not None:
            CenterViewRequest.AddTree(b, _tree_ref(b, tree))
        return CenterViewRequest.End(b)
    return RequestBody.RequestBody.CenterViewRequest, build


def region(nodes, min_length, limit, tree=None, allowed=((), (), ())):
    def build(b):
        f = _filter(b, allowed)
        v = _ints(b, nodes)
        RegionRequest.Start(b)
        RegionRequest.AddNodes(b, v)
        RegionRequest.AddMinLength(b, int(min_length))
        RegionRequest.AddLimit(b, int(limit))
        if f is not None:
            RegionRequest.AddFilter(b, f)
        if tree is not None:
            RegionRequest.AddTree(b, _tree_ref(b, tree))
        return RegionRequest.End(b)
    return RequestBody.RequestBody.RegionRequest, build


def knn(query, k, scope, region_nodes, motions, min_gap, exact, allowed=((), (), ())):
    """query: ("frame", (clip, frame)), ("code", floats) or ("window", (positions, fps))."""
    kind, value = query

    def build(b):
        if kind == "frame":
            FrameQuery.Start(b)
            FrameQuery.AddMotion(b, FrameRef.CreateFrameRef(b, int(value[0]), int(value[1])))
            q, q_type = FrameQuery.End(b), KnnQuery.KnnQuery.FrameQuery
        elif kind == "code":
            v = _floats(b, value)
            CodeQuery.Start(b)
            CodeQuery.AddCode(b, v)
            q, q_type = CodeQuery.End(b), KnnQuery.KnnQuery.CodeQuery
        else:
            positions, fps = value
            v = _floats(b, positions)
            WindowQuery.Start(b)
            WindowQuery.AddPositions(b, v)
            WindowQuery.AddFps(b, float(fps))
            q, q_type = WindowQuery.End(b), KnnQuery.KnnQuery.WindowQuery
        nodes = _ints(b, region_nodes) if len(region_nodes) else None
        refs = (_frame_refs(b, KnnRequest.StartMotionsVector, motions) if len(motions) else None)
        f = _filter(b, allowed)
        KnnRequest.Start(b)
        KnnRequest.AddQueryType(b, q_type)
        KnnRequest.AddQuery(b, q)
        KnnRequest.AddK(b, int(k))
        KnnRequest.AddScope(b, int(scope))
        if nodes is not None:
            KnnRequest.AddRegionNodes(b, nodes)
        if refs is not None:
            KnnRequest.AddMotions(b, refs)
        KnnRequest.AddMinGap(b, int(min_gap))
        KnnRequest.AddExact(b, bool(exact))
        if f is not None:
            KnnRequest.AddFilter(b, f)
        return KnnRequest.End(b)
    return RequestBody.RequestBody.KnnRequest, build


def recluster(motions, region_nodes, min_length, preference_factor, preference, damping,
              max_iter, convergence_iter, allowed=((), (), ())):
    def build(b):
        refs = (_frame_refs(b, ReclusterRequest.StartMotionsVector, motions)
                if len(motions) else None)
        nodes = _ints(b, region_nodes) if len(region_nodes) else None
        f = _filter(b, allowed)
        ReclusterRequest.Start(b)
        if f is not None:
            ReclusterRequest.AddFilter(b, f)
        if refs is not None:
            ReclusterRequest.AddMotions(b, refs)
        if nodes is not None:
            ReclusterRequest.AddRegionNodes(b, nodes)
        ReclusterRequest.AddMinLength(b, int(min_length))
        ReclusterRequest.AddPreferenceFactor(b, float(preference_factor))
        if preference is not None:
            ReclusterRequest.AddPreference(b, float(preference))
        ReclusterRequest.AddDamping(b, float(damping))
        ReclusterRequest.AddMaxIter(b, int(max_iter))
        ReclusterRequest.AddConvergenceIter(b, int(convergence_iter))
        return ReclusterRequest.End(b)
    return RequestBody.RequestBody.ReclusterRequest, build


def poses(frames):
    def build(b):
        refs = _frame_refs(b, PosesRequest.StartFramesVector, frames)
        PosesRequest.Start(b)
        PosesRequest.AddFrames(b, refs)
        return PosesRequest.End(b)
    return RequestBody.RequestBody.PosesRequest, build


def clip(clip_index, start, count):
    def build(b):
        ClipRequest.Start(b)
        ClipRequest.AddClip(b, int(clip_index))
        ClipRequest.AddStart(b, int(start))
        ClipRequest.AddCount(b, int(count))
        return ClipRequest.End(b)
    return RequestBody.RequestBody.ClipRequest, build


def new_builder():
    return flatbuffers.Builder(1024)

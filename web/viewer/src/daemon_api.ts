// Each posetree request the viewer makes, built with the generated FlatBuffers code, and its
// reply read into plain arrays.
import * as flatbuffers from 'flatbuffers';
import { CenterViewRequest } from './gen/posetree/protocol/center-view-request';
import { CenterViewResponse } from './gen/posetree/protocol/center-view-response';
import { ClipRequest } from './gen/posetree/protocol/clip-request';
import { ClipResponse } from './gen/posetree/protocol/clip-response';
import { FrameQuery } from './gen/posetree/protocol/frame-query';
import { FrameRef } from './gen/posetree/protocol/frame-ref';
import { InfoRequest } from './gen/posetree/protocol/info-request';
import { InfoResponse } from './gen/posetree/protocol/info-response';
import { KnnQuery } from './gen/posetree/protocol/knn-query';
import { KnnRequest } from './gen/posetree/protocol/knn-request';
import { KnnResponse } from './gen/posetree/protocol/knn-response';
import { PosesRequest } from './gen/posetree/protocol/poses-request';
import { PosesResponse } from './gen/posetree/protocol/poses-response';
import { ReclusterRequest } from './gen/posetree/protocol/recluster-request';
import { ReclusterResponse } from './gen/posetree/protocol/recluster-response';
import { RegionRequest } from './gen/posetree/protocol/region-request';
import { RegionResponse } from './gen/posetree/protocol/region-response';
import { RequestBody } from './gen/posetree/protocol/request-body';
import { TreeRef } from './gen/posetree/protocol/tree-ref';
import { TreeRequest } from './gen/posetree/protocol/tree-request';
import { TreeResponse } from './gen/posetree/protocol/tree-response';
import { WindowQuery } from './gen/posetree/protocol/window-query';
import { ProtocolSocket } from './protocol_socket';

export interface Timed<T> { value: T; ms: number; }
export interface Clip { name: string; firstFrame: number; frameCount: number; }
export interface Info { fps: number; clips: Clip[]; exemplars: number; frames: number;
                        windowFrames: number; levels: number[]; limits: Record<string, number>; }
export interface TreeLevel { level: number; node: number; }
export interface Tree {
  ref: TreeLevel | null; leafCount: number; nodeCount: number;
  edges: Int32Array;            // pairs a, b
  layout: Float32Array;         // x, y per node
  parent: Int32Array; root: number;
  leafClips: Uint32Array; leafFrames: Uint32Array;  // each leaf's exemplar frame
  leafLevel: number; leafNodes: Uint32Array; leafMembers: Uint32Array;
  leafFrameCounts: Float64Array;  // frames below each leaf
}
export interface Segment { clip: number; start: number; end: number; centre: number; }
export interface Match { clip: number; frame: number; distance: number; }
export interface Motion { clip: number; frame: number; }
export interface Recluster { motions: Motion[]; clusters: { exemplar: number; members: number[] }[];
                             iterations: number; converged: boolean; preference: number; }

function treeRef(b: flatbuffers.Builder, ref: TreeLevel | null, add: (o: number) => void) {
  if (ref) add(TreeRef.createTreeRef(b, ref.level, ref.node));
}

function frameRefs(b: flatbuffers.Builder, start: (n: number) => void, motions: Motion[]) {
  start(motions.length);
  for (let i = motions.length - 1; i >= 0; --i)
    FrameRef.createFrameRef(b, motions[i].clip, motions[i].frame);
  return b.endVector();
}

// A vector of structs of `words` 4-byte fields each (Edge, Point, FrameRef), copied at once from
// its first element's position: an accessor object per element made the 5,000-leaf tree's
// 27,000 elements a garbage collection on the way to the first view. FlatBuffers is little-endian,
// as every browser's typed arrays are.
function structWords(first: { bb: flatbuffers.ByteBuffer | null; bb_pos: number } | null, count: number,
                     words: number): ArrayBuffer {
  if (!first || !first.bb || count === 0) return new ArrayBuffer(0);
  return first.bb.bytes().slice(first.bb_pos, first.bb_pos + 4 * words * count).buffer;
}

export class DaemonApi {
  constructor(readonly socket: ProtocolSocket) {}

  async info(): Promise<Timed<Info>> {
    const r = await this.socket.call('info', RequestBody.InfoRequest,
                                      (b) => { InfoRequest.startInfoRequest(b); return InfoRequest.endInfoRequest(b); });
    const i = r.response.body(new InfoResponse()) as InfoResponse;
    const clips: Clip[] = [];
    for (let c = 0; c < i.clipsLength(); ++c) {
      const ci = i.clips(c)!;
      clips.push({ name: ci.name() ?? '', firstFrame: Number(ci.firstFrame()), frameCount: ci.frameCount() });
    }
    const limits = JSON.parse(i.limitsJson() ?? '{}');
    this.socket.maxMessageBytes = limits.max_message_bytes ?? this.socket.maxMessageBytes;
    return { ms: r.ms, value: { fps: i.fps(), clips, exemplars: i.exemplarCount(),
      frames: Number(i.frameCount()), windowFrames: i.windowFrames(),
      levels: Array.from(i.levelExemplarsArray() ?? []), limits } };
  }

  async tree(ref: TreeLevel | null): Promise<Timed<Tree>> {
    const r = await this.socket.call('tree', RequestBody.TreeRequest, (b) => {
      TreeRequest.startTreeRequest(b);
      treeRef(b, ref, (o) => TreeRequest.addTree(b, o));
      return TreeRequest.endTreeRequest(b);
    });
    const t = r.response.body(new TreeResponse()) as TreeResponse;
    const nodes = t.nodeCount(), leaves = t.leafCount();
    const edges = new Int32Array(structWords(t.edges(0), t.edgesLength(), 2));
    const layout = new Float32Array(structWords(t.layout(0), t.layoutLength(), 2));
    if (layout.length < 2 * nodes) throw new Error(`tree: ${layout.length / 2} layout points for ${nodes} nodes`);
    const exemplars = new Uint32Array(structWords(t.leafExemplars(0), t.leafExemplarsLength(), 2));
    if (exemplars.length < 2 * leaves) throw new Error(`tree: ${exemplars.length / 2} leaf exemplars for ${leaves} leaves`);
    const leafClips = new Uint32Array(leaves), leafFrames = new Uint32Array(leaves);
    for (let l = 0; l < leaves; ++l) { leafClips[l] = exemplars[2 * l]; leafFrames[l] = exemplars[2 * l + 1]; }
    const counts = new Float64Array(leaves);
    for (let l = 0; l < t.leafFramesLength(); ++l) counts[l] = Number(t.leafFrames(l));
    return { ms: r.ms, value: { ref, leafCount: leaves, nodeCount: nodes, edges, layout,
      parent: t.parentArray()!.slice(), root: t.root(), leafClips, leafFrames,
      leafLevel: t.leafLevel(), leafNodes: (t.leafNodesArray() ?? new Uint32Array(leaves)).slice(),
      leafMembers: (t.leafMembersArray() ?? new Uint32Array(leaves)).slice(), leafFrameCounts: counts } };
  }

  async center(leaf: number, ref: TreeLevel | null): Promise<Timed<Uint16Array>> {
    const r = await this.socket.call('center view', RequestBody.CenterViewRequest, (b) => {
      CenterViewRequest.startCenterViewRequest(b);
      CenterViewRequest.addExemplar(b, leaf);
      treeRef(b, ref, (o) => CenterViewRequest.addTree(b, o));
      return CenterViewRequest.endCenterViewRequest(b);
    });
    const c = r.response.body(new CenterViewResponse()) as CenterViewResponse;
    return { ms: r.ms, value: c.edgeCountsArray()!.slice() };
  }

  async region(nodes: number[], ref: TreeLevel | null): Promise<Timed<{ segments: Segment[]; total: number }>> {
    const r = await this.socket.call('region', RequestBody.RegionRequest, (b) => {
      const list = RegionRequest.createNodesVector(b, nodes);
      RegionRequest.startRegionRequest(b);
      RegionRequest.addNodes(b, list);
      treeRef(b, ref, (o) => RegionRequest.addTree(b, o));
      return RegionRequest.endRegionRequest(b);
    });
    const g = r.response.body(new RegionResponse()) as RegionResponse;
    const segments: Segment[] = [];
    for (let s = 0; s < g.segmentsLength(); ++s) {
      const x = g.segments(s)!;
      segments.push({ clip: x.clip(), start: x.start(), end: x.end(), centre: x.centre() });
    }
    return { ms: r.ms, value: { segments, total: g.totalSegments() } };
  }

  private async knn(what: string, k: number, minGap: number, type: KnnQuery,
                    query: (b: flatbuffers.Builder) => flatbuffers.Offset): Promise<Timed<Match[]>> {
    const r = await this.socket.call(what, RequestBody.KnnRequest, (b) => {
      const q = query(b);
      KnnRequest.startKnnRequest(b);
      KnnRequest.addQueryType(b, type);
      KnnRequest.addQuery(b, q);
      KnnRequest.addK(b, k);
      KnnRequest.addMinGap(b, minGap);
      return KnnRequest.endKnnRequest(b);
    });
    const kr = r.response.body(new KnnResponse()) as KnnResponse;
    const matches: Match[] = [];
    for (let m = 0; m < kr.matchesLength(); ++m) {
      const x = kr.matches(m)!;
      matches.push({ clip: x.clip(), frame: x.frame(), distance: x.distance() });
    }
    return { ms: r.ms, value: matches };
  }

  knnFrame(motion: Motion, k: number, minGap: number) {
    return this.knn('knn', k, minGap, KnnQuery.FrameQuery, (b) => {
      FrameQuery.startFrameQuery(b);
      FrameQuery.addMotion(b, FrameRef.createFrameRef(b, motion.clip, motion.frame));
      return FrameQuery.endFrameQuery(b);
    });
  }

  // positions: frames x 16 x 3, Y up, at `fps` (the daemon resamples and normalizes them).
  knnWindow(positions: Float32Array, fps: number, k: number, minGap: number) {
    return this.knn('knn by example', k, minGap, KnnQuery.WindowQuery, (b) => {
      const list = WindowQuery.createPositionsVector(b, positions);
      WindowQuery.startWindowQuery(b);
      WindowQuery.addPositions(b, list);
      WindowQuery.addFps(b, fps);
      return WindowQuery.endWindowQuery(b);
    });
  }

  async recluster(nodes: number[], ref: TreeLevel | null, factor: number): Promise<Timed<Recluster>> {
    const r = await this.socket.call('recluster', RequestBody.ReclusterRequest, (b) => {
      const list = ReclusterRequest.createRegionNodesVector(b, nodes);
      ReclusterRequest.startReclusterRequest(b);
      ReclusterRequest.addRegionNodes(b, list);
      ReclusterRequest.addPreferenceFactor(b, factor);
      treeRef(b, ref, (o) => ReclusterRequest.addRegionTree(b, o));
      return ReclusterRequest.endReclusterRequest(b);
    });
    const x = r.response.body(new ReclusterResponse()) as ReclusterResponse;
    const motions: Motion[] = [];
    for (let m = 0; m < x.motionsLength(); ++m) motions.push({ clip: x.motions(m)!.clip(), frame: x.motions(m)!.frame() });
    const clusters = [];
    for (let c = 0; c < x.clustersLength(); ++c) {
      const cl = x.clusters(c)!;
      clusters.push({ exemplar: cl.exemplar(), members: Array.from(cl.membersArray() ?? []) });
    }
    return { ms: r.ms, value: { motions, clusters, iterations: x.iterations(), converged: x.converged(),
                                preference: x.preference() } };
  }

  async poses(frames: Motion[]): Promise<Timed<Float32Array>> {
    const r = await this.socket.call('poses', RequestBody.PosesRequest, (b) => {
      const list = frameRefs(b, (n) => PosesRequest.startFramesVector(b, n), frames);
      return PosesRequest.createPosesRequest(b, list);
    });
    const p = r.response.body(new PosesResponse()) as PosesResponse;
    return { ms: r.ms, value: p.positionsArray()!.slice() };
  }

  async clip(clip: number, start: number, count: number): Promise<Timed<{ fps: number; positions: Float32Array }>> {
    const r = await this.socket.call('clip', RequestBody.ClipRequest,
                                      (b) => ClipRequest.createClipRequest(b, clip, start, count));
    const c = r.response.body(new ClipResponse()) as ClipResponse;
    return { ms: r.ms, value: { fps: c.fps(), positions: (c.positionsArray() ?? new Float32Array()).slice() } };
  }
}

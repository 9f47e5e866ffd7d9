// The viewer page: connects to the gateway, draws the tree view, and wires selections to the center
// view and the motion view (region, KNN, re-clustering, query by example).
import { CenterView } from './center_view';
import { counted } from './counted';
import { DaemonApi, Info, Match, Segment, Tree, TreeLevel } from './daemon_api';
import { MotionPanel, ListedMotion, kMaxFigures } from './motion_panel';
import type { MotionPlayer } from './motion_player';
import { ProtocolSocket } from './protocol_socket';
import { StatusLine } from './status_line';
import { TreeView } from './tree_view';
import { ExampleFiles, DroppedFile } from './example_files';
import { ExampleMotion, windowAround } from './example_motion';

performance.mark('script');  // where the first view's time goes (tools/bench/bench_viewer.mjs)
const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

const socket = new ProtocolSocket(`ws://${location.host}/ws`);
const api = new DaemonApi(socket);
const status = new StatusLine($('latency'), $('errors'));
socket.onTrouble = (text) => status.error(text);

let info: Info | null = null;
let tree: Tree | null = null;
let treePoses = new Float32Array(0);
const treeStack: (TreeLevel | null)[] = [];
let selection: { nodes: number[]; label: string } | null = null;
let dropped: ExampleMotion | null = null;
const exampleFiles = new ExampleFiles();

const viewer = {
  api, socket, status, firstTreeMs: -1, treeTimes: { tree_ms: 0, poses_ms: 0, draw_ms: 0, layout_ms: 0, stroke_ms: 0 }, clusterCount: -1, reclusterFactor: NaN,
  tree: () => tree, selection: () => selection, busy: 0,
  treeView: null as unknown as TreeView, centerView: null as CenterView | null,
  player: null as MotionPlayer | null, panel: null as unknown as MotionPanel,
};
(window as unknown as { posetreeViewer: typeof viewer }).posetreeViewer = viewer;

// Runs one user action: latency shown, any error shown as text, `busy` counted for tests.
async function act<T>(what: string, f: () => Promise<T>): Promise<T | undefined> {
  ++viewer.busy;
  status.busy(what);
  const t0 = performance.now();
  try {
    const r = await f();
    status.timed(what, performance.now() - t0);
    return r;
  } catch (e) {
    status.error(e);
    status.timed(`${what} failed`, performance.now() - t0);
    return undefined;
  } finally {
    --viewer.busy;
  }
}

const clipName = (clip: number) => info?.clips[clip]?.name ?? `clip ${clip}`;
const clipLength = (clip: number) => info?.clips[clip]?.frameCount ?? 0;

function describeLeaf(leaf: number): string {
  const t = tree!;
  let text = `leaf ${leaf}: ${clipName(t.leafClips[leaf])} frame ${t.leafFrames[leaf]} · cluster of ${counted(t.leafFrameCounts[leaf], 'frame')}`;
  if (t.leafLevel > 0) text += ` · ${counted(t.leafMembers[leaf], 'exemplar')} on level ${t.leafLevel - 1} (click, then "open")`;
  return text;
}

async function posesOf(motions: { clip: number; frame: number }[]): Promise<Float32Array> {
  const out = new Float32Array(motions.length * 48);
  // Each reply within half the daemon's per-client budget of unsent reply bytes (a larger one is
  // refused as Busy): 192 bytes a pose.
  const budget = info?.limits.max_queued_reply_bytes ?? (1 << 20);
  const chunk = Math.max(1, Math.min(info?.limits.max_list ?? 100000, 20000, Math.floor(budget / 2 / 192)));
  // All chunks asked at once: the gateway answers them in order without a round trip between.
  const asked = [];
  for (let i = 0; i < motions.length; i += chunk) asked.push(api.poses(motions.slice(i, i + chunk)).then((r) => out.set(r.value, i * 48)));
  await Promise.all(asked);
  return out;
}

// `asked`: the Tree request already sent for `ref`, if any.
async function loadTree(ref: TreeLevel | null, asked?: ReturnType<DaemonApi['tree']>) {
  await act(ref ? `tree of level ${ref.level} node ${ref.node}` : 'tree', async () => {
    const reply = await (asked ?? api.tree(ref));
    performance.mark('tree');
    const t = reply.value;
    const leaves = Array.from({ length: t.leafCount }, (_, l) => ({ clip: t.leafClips[l], frame: t.leafFrames[l] }));
    const p0 = performance.now();
    treePoses = await posesOf(leaves);
    performance.mark('poses');
    viewer.treeTimes = { tree_ms: reply.ms, poses_ms: performance.now() - p0, draw_ms: 0, layout_ms: 0, stroke_ms: 0 };
    const d0 = performance.now();
    tree = t;
    viewer.treeView.show(t, treePoses);
    viewer.treeTimes.layout_ms = performance.now() - d0;
    $('tree-title').textContent = ref
      ? `tree of level ${ref.level} exemplar ${ref.node}: ${counted(t.leafCount, 'leaf', 'leaves')} (level ${t.leafLevel})`
      : `tree: ${counted(t.leafCount, 'leaf', 'leaves')}${t.leafLevel > 0 ? ` (level ${t.leafLevel} exemplars)` : ''}`;
    $<HTMLButtonElement>('tree-up').hidden = treeStack.length === 0;
    await new Promise((r) => requestAnimationFrame(r));
    viewer.treeTimes.draw_ms = performance.now() - d0;
    viewer.treeTimes.stroke_ms = viewer.treeView.canvas.strokeMs;
    if (viewer.firstTreeMs < 0) {
      viewer.firstTreeMs = performance.now();
      performance.mark('first-view');
      // three.js fetched and parsed after the first view, once idle: after the tree's bitmap margins.
      requestIdleCallback(() => void loadPlayer().catch(() => {}), { timeout: 1000 });
    }
    $('tree-times').textContent = `tree ${viewer.treeTimes.tree_ms.toFixed(1)} ms, poses ${viewer.treeTimes.poses_ms.toFixed(1)} ms, ` +
      `drawn in ${viewer.treeTimes.draw_ms.toFixed(0)} ms`;
  });
}

async function centre(leaf: number) {
  await act('center view', async () => {
    const counts = (await api.center(leaf, tree!.ref)).value;
    centerView().show(leaf, counts, treePoses);
    const open = $<HTMLButtonElement>('open-tree');
    open.hidden = tree!.leafLevel === 0;
    open.onclick = () => { treeStack.push(tree!.ref); void loadTree({ level: tree!.leafLevel, node: tree!.leafNodes[leaf] }); };
  });
}

// Plays the first motions of the list, each its range (at most 10 s) from the daemon's Clip.
async function play(motions: ListedMotion[]) {
  const shown = motions.slice(0, kMaxFigures);
  const fps = info?.fps ?? 30;
  const clips = await Promise.all(shown.map((m) =>
    api.clip(m.clip, m.start, Math.max(1, Math.min(m.end - m.start, Math.round(fps * 10))))));
  (await player()).show(shown.map((m, i) => ({ label: `${m.name} ${m.start}`, frames: clips[i].value.positions })), fps);
}

function segmentMotion(s: Segment): ListedMotion {
  return { clip: s.clip, name: clipName(s.clip), start: s.start, end: s.end, frame: s.centre, note: counted(s.end - s.start, 'frame') };
}

// A motion around one frame: the encoder's window, within the clip.
function windowMotion(clip: number, frame: number, note: string): ListedMotion {
  const half = Math.floor((info?.windowFrames ?? 61) / 2);
  return { clip, name: clipName(clip), start: Math.max(0, frame - half),
           end: Math.min(clipLength(clip), frame + half + 1), frame, note };
}

async function selectRegion(nodes: number[], label: string) {
  selection = { nodes, label };
  viewer.clusterCount = -1;
  $('cluster-count').textContent = '';
  await act('region', async () => {
    const r = (await api.region(nodes, tree!.ref)).value;
    const motions = r.segments.map(segmentMotion);
    viewer.panel.showMotions(`${label}: ${r.segments.length} of ${r.total} segments`, motions);
    await play(motions);
  });
}

const knnK = () => Number($<HTMLInputElement>('knn-k').value);
const knnGap = () => Number($<HTMLInputElement>('knn-gap').value);

async function showMatches(title: string, matches: Match[]) {
  const motions = matches.map((m) => windowMotion(m.clip, m.frame, `d ${m.distance.toFixed(4)}`));
  viewer.panel.showMotions(title, motions);
  await play(motions);
}

async function knnFrom(m: ListedMotion) {
  await act('knn', async () => {
    const matches = (await api.knnFrame({ clip: m.clip, frame: m.frame }, knnK(), knnGap())).value;
    await showMatches(`${matches.length} nearest to ${m.name} frame ${m.frame}`, matches);
  });
}

const factorOf = (slider: number) => Math.pow(10, (slider - 50) / 25);

async function recluster() {
  if (!selection) { status.error('recluster: select a branch or a leaf of the tree first'); return; }
  const factor = factorOf(Number($<HTMLInputElement>('preference').value));
  const sel = selection;
  await act('recluster', async () => {
    const r = (await api.recluster(sel.nodes, tree!.ref, factor)).value;
    const motion = (i: number) => windowMotion(r.motions[i].clip, r.motions[i].frame, '');
    const clusters = r.clusters.map((c) => ({ exemplar: { ...motion(c.exemplar), note: counted(c.members.length, 'member') },
                                              members: c.members.map(motion) }));
    viewer.clusterCount = r.clusters.length;
    viewer.reclusterFactor = factor;
    $('cluster-count').textContent = `${counted(r.clusters.length, 'cluster')} of ${counted(r.motions.length, 'motion')}`;
    viewer.panel.showClusters(`${sel.label}: ${counted(r.clusters.length, 'cluster')} (preference ${r.preference.toFixed(3)}, factor ${factor.toPrecision(3)})`, clusters);
    await play(clusters.map((c) => c.exemplar));
  });
}

function setupDrop() {
  const zone = $('drop');
  document.addEventListener('dragover', (e) => { e.preventDefault(); zone.classList.add('over'); });
  document.addEventListener('dragleave', () => zone.classList.remove('over'));
  document.addEventListener('drop', async (e) => {
    e.preventDefault();
    zone.classList.remove('over');
    await loadExample(Array.from(e.dataTransfer?.files ?? []));
  });
  $<HTMLInputElement>('example-file').onchange = async (e) => {
    const input = e.target as HTMLInputElement;
    await loadExample(Array.from(input.files ?? []));
    input.value = '';  // the same file chosen again is read again
  };
  $<HTMLButtonElement>('example-find').onclick = () => findExample();
}

async function loadExample(files: DroppedFile[]) {
  if (!files.length) return;
  dropped = null;
  $('example').hidden = true;
  let read;
  try { read = await exampleFiles.read(files); } catch (e) { status.error(e); return; }
  if ('skeleton' in read) { $('drop-note').textContent = read.skeleton; return; }
  dropped = read.motion;
  $('drop-note').textContent = '';
  // Frames are counted at the index's rate, as the CLI's --frame counts them.
  const indexFps = info?.fps ?? 30, frames = Math.floor((dropped.frames * indexFps) / dropped.fps);
  const frame = $<HTMLInputElement>('example-frame');
  frame.max = String(frames - 1);
  frame.value = String(Math.min(frames - 1, Math.round(indexFps)));
  $('example-name').textContent = `${read.name}: ${frames} frames at ${indexFps} fps (${dropped.frames} at ${dropped.fps.toFixed(1)} in the file${read.source ? `; ${read.source}` : ''})`;
  $('example').hidden = false;
}

async function findExample() {
  if (!dropped || !info) return;
  const frame = Number($<HTMLInputElement>('example-frame').value);
  const window = windowAround(dropped, frame, info.windowFrames, info.fps);
  const d = dropped;
  await act('knn by example', async () => {
    const matches = (await api.knnWindow(window, d.fps, knnK(), knnGap())).value;
    await showMatches(`${matches.length} nearest to the dropped file's frame ${frame}`, matches);
  });
}

// The center view is made on first use; the motion view's figures, the one view in 3-D, load
// three.js (a separate chunk, 480 KB) and make their WebGL context only when first shown.
function centerView(): CenterView {
  if (!viewer.centerView) {
    viewer.centerView = new CenterView($('center'), $('center-legend'));
    viewer.centerView.onPick = (leaf) => { viewer.treeView.markSubtree(leaf); void centre(leaf); void selectRegion([leaf], `leaf ${leaf}`); };
  }
  return viewer.centerView;
}

let playerModule: Promise<typeof import('./motion_player')> | null = null;
const loadPlayer = () => (playerModule ??= import('./motion_player'));

async function player(): Promise<MotionPlayer> {
  const { MotionPlayer } = await loadPlayer();
  viewer.player ??= new MotionPlayer($('figures'), $<HTMLInputElement>('scrubber'), $<HTMLButtonElement>('play'));
  return viewer.player;
}

async function start() {
  // Info and the top tree are asked for first, so their round trips overlap the page's setting up.
  const askedInfo = act('info', async () => (await api.info()).value);
  const askedTree = api.tree(null);
  askedTree.catch(() => {});  // a daemon that is down is reported by Info's failure
  viewer.treeView = new TreeView($('tree'), $('tooltip'), {
    describeLeaf,
    onLeaf: (leaf) => { void centre(leaf); void selectRegion([leaf], `leaf ${leaf}`); },
    onBranch: (node) => void selectRegion([node], `branch below node ${node}`),
  });
  performance.mark('views');
  viewer.panel = new MotionPanel($('motions'), $('motions-title'), { onKnn: (m) => void knnFrom(m) });
  let debounce = 0;
  const slider = $<HTMLInputElement>('preference');
  slider.oninput = () => {
    $('preference-value').textContent = `x${factorOf(Number(slider.value)).toPrecision(3)}`;
    clearTimeout(debounce);
    debounce = window.setTimeout(() => void recluster(), 250);
  };
  $<HTMLButtonElement>('tree-up').onclick = () => void loadTree(treeStack.pop() ?? null);
  setupDrop();
  const i = await askedInfo;
  if (!i) {
    $('index-info').textContent = 'no index';
    $('tree-title').textContent = 'no index: see the error above';
    return;
  }
  performance.mark('info');
  info = i;
  $('index-info').textContent = `${counted(i.frames, 'frame')} at ${i.fps} fps, ${counted(i.exemplars, 'exemplar')}, ${counted(i.clips.length, 'clip')}` +
    (i.levels.length > 1 ? `, levels ${i.levels.join(' / ')}` : '');
  await loadTree(null, askedTree);
}

// Whatever stops the page from starting is said on the page (no WebGL is said when a motion plays).
start().catch((e) => status.error(`the viewer could not start: ${e instanceof Error ? e.message : String(e)}`));

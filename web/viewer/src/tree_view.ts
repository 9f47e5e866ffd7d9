// The tree view: the unrooted tree in the daemon's equal-angle layout with a three-quarter pose
// glyph at every leaf; hover names the exemplar, a click on a leaf or a branch selects it.
import type { Tree } from './daemon_api';
import { PanZoomCanvas } from './pan_zoom_canvas';
import { chooseGlyphs } from './glyph_selection';
import { glyphSegments, glyphStrokes, kGlyphFloats } from './skeleton';
import { css, Stroke } from './strokes';

const kGlyphFill = 0.9;  // a glyph's height, of its size
// From this zoom on every leaf has its glyph: those that still overlap lie practically on one spot.
const kEveryGlyphZoom = 256;
const kEdge = { colour: css([0.62, 0.62, 0.6]), width: 1 }, kDot = { colour: css([0.3, 0.3, 0.3]), width: 1.5 };
const kSelected = { colour: css([0.95, 0.55, 0.05]), width: 1.5 };

export interface TreeViewHooks {
  describeLeaf: (leaf: number) => string;
  onLeaf: (leaf: number) => void;
  onBranch: (node: number) => void;  // the node below the clicked edge, hung from the root
}

export class TreeView {
  readonly canvas: PanZoomCanvas;
  private tree: Tree | null = null;
  private glyphs = new Float32Array(0);  // the glyphs drawn at this zoom, kGlyphFloats each
  private glyphLines: Stroke[] = [];
  private edges: Stroke | null = null;
  private highlight: Stroke | null = null;
  private centres = new Float32Array(0);  // each leaf's glyph centre
  private glyphSize = 1;  // at zoom 1 and below
  private sizes = new Float32Array(0);  // each leaf's glyph size (its dot's, without one)
  private dots: Stroke | null = null;  // a cross (2 segments) per leaf without its glyph
  private leafXY = new Float32Array(0);
  private dirXY = new Float32Array(0);
  private unitBoxes = new Float32Array(0);
  private poses = new Float32Array(0);
  private glyphZoom = NaN;

  constructor(element: HTMLElement, private tooltip: HTMLElement, private hooks: TreeViewHooks) {
    this.canvas = new PanZoomCanvas(element, '#fbfaf7');
    this.canvas.onHover = (wx, wy, px, py) => this.hover(wx, wy, px, py);
    this.canvas.onClick = (wx, wy) => this.click(wx, wy);
    this.canvas.onZoom = (zoom) => this.placeGlyphs(zoom);
    this.canvas.element.addEventListener('pointerleave', () => (this.tooltip.hidden = true));
  }

  // Draws `tree` with `poses` (16 x 3 floats per leaf, its exemplar's pose).
  show(tree: Tree, poses: Float32Array) {
    this.tree = tree;
    this.glyphs = new Float32Array(0);
    this.glyphLines = [];
    this.dots = this.highlight = null;
    const L = tree.layout;
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (let n = 0; n < tree.nodeCount; ++n) {
      x0 = Math.min(x0, L[2 * n]); x1 = Math.max(x1, L[2 * n]);
      y0 = Math.min(y0, L[2 * n + 1]); y1 = Math.max(y1, L[2 * n + 1]);
    }
    // A glyph per leaf's share of the drawing's area, so neighbours rarely overlap.
    const extent = Math.max(x1 - x0, y1 - y0, 1e-6);
    this.glyphSize = Math.min(extent / 8, 1.6 * Math.sqrt(((x1 - x0) * (y1 - y0) || extent * extent) / tree.leafCount));
    const edges = new Float32Array(2 * tree.edges.length);
    for (let e = 0; e < tree.edges.length; e += 2) {
      const a = tree.edges[e], b = tree.edges[e + 1];
      edges.set([L[2 * a], L[2 * a + 1], L[2 * b], L[2 * b + 1]], 2 * e);
    }
    this.edges = { segments: edges, ...kEdge };
    // Each glyph sits just outside its leaf, along its edge to the parent.
    const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2, n = tree.leafCount, unit = new Float32Array(kGlyphFloats);
    this.leafXY = new Float32Array(2 * n); this.dirXY = new Float32Array(2 * n); this.unitBoxes = new Float32Array(4 * n);
    for (let l = 0; l < n; ++l) {
      const p = tree.parent[l];
      const dx = L[2 * l] - (p >= 0 ? L[2 * p] : cx), dy = L[2 * l + 1] - (p >= 0 ? L[2 * p + 1] : cy);
      const norm = Math.hypot(dx, dy) || 1;
      this.leafXY[2 * l] = L[2 * l]; this.leafXY[2 * l + 1] = L[2 * l + 1];
      this.dirXY[2 * l] = dx / norm; this.dirXY[2 * l + 1] = dy / norm;
      glyphSegments(unit, 0, poses, l * 48, 0, 0, kGlyphFill);
      this.unitBoxes.set(boxOf(unit, 0, kGlyphFloats), 4 * l);
    }
    this.poses = poses;
    this.glyphZoom = NaN;
    const pad = this.glyphSize;
    this.canvas.fit(x0 - pad, x1 + pad, y0 - pad, y1 + pad);
  }

  // The glyphs for the zoom, in steps of a factor sqrt(2): a glyph grows by the square root of the
  // zoom, so each step makes room for more of them; the leaves without one get a dot.
  private placeGlyphs(zoom: number) {
    const step = Math.pow(2, Math.round(2 * Math.log2(Math.max(zoom, 1))) / 2);
    if (!this.tree || step === this.glyphZoom) return;
    this.glyphZoom = step;
    const size = this.glyphSize / Math.sqrt(step), n = this.tree.leafCount;
    const choice = chooseGlyphs(this.leafXY, this.dirXY, this.unitBoxes, this.tree.leafFrameCounts, size, step >= kEveryGlyphZoom);
    this.centres = choice.centres;
    this.sizes = new Float32Array(n);
    let shown = 0;
    for (let l = 0; l < n; ++l) shown += choice.shown[l];
    this.glyphs = new Float32Array(shown * kGlyphFloats);
    const dots = new Float32Array((n - shown) * 8), dot = size * 0.05;
    for (let l = 0, g = 0, d = 0; l < n; ++l) {
      if (choice.shown[l]) {
        glyphSegments(this.glyphs, kGlyphFloats * g++, this.poses, l * 48, this.centres[2 * l], this.centres[2 * l + 1], size * kGlyphFill);
        this.sizes[l] = size;
        continue;
      }
      const x = this.leafXY[2 * l], y = this.leafXY[2 * l + 1];
      this.centres[2 * l] = x; this.centres[2 * l + 1] = y;
      this.sizes[l] = 4 * dot;
      dots.set([x - dot, y, x + dot, y, x, y - dot, x, y + dot], 8 * d++);
    }
    this.glyphLines = glyphStrokes(this.glyphs, 1.25);
    this.dots = { segments: dots, ...kDot };
    this.restroke();
    this.canvas.element.dataset.glyphs = String(this.glyphCount());
  }

  // What the canvas draws, back to front: edges, the selection, dots, glyphs.
  private restroke() {
    this.canvas.strokes = [this.edges, this.highlight, this.dots, ...this.glyphLines].filter((s): s is Stroke => s !== null);
  }

  // Glyphs drawn: counted from the segments the canvas strokes.
  glyphCount(): number { return this.glyphs.length / kGlyphFloats; }

  // Leaves drawn as a dot (a cross of 2 segments) at this zoom, their glyph waiting for room.
  dotCount(): number { return this.dots ? this.dots.segments.length / 8 : 0; }

  // Each drawn glyph's box (x0, y0, x1, y1 in world units), from its segments.
  glyphBoxes(): number[][] {
    const boxes: number[][] = [];
    for (let g = 0; g < this.glyphs.length; g += kGlyphFloats) boxes.push(boxOf(this.glyphs, g, g + kGlyphFloats));
    return boxes;
  }

  // Whether `leaf` has its glyph at this zoom.
  hasGlyph(leaf: number): boolean { return this.sizes[leaf] >= this.glyphSize / 8; }

  leafPage(leaf: number): [number, number] {
    return this.canvas.toPage(this.centres[2 * leaf], this.centres[2 * leaf + 1]);
  }

  // The middle of the edge from `node` to its parent, in page coordinates.
  branchPage(node: number): [number, number] {
    const t = this.tree!, p = t.parent[node], L = t.layout;
    return this.canvas.toPage((L[2 * node] + L[2 * p]) / 2, (L[2 * node + 1] + L[2 * p + 1]) / 2);
  }

  // What a click at page (px, py) would select.
  hitTest(px: number, py: number): { leaf: number } | { branch: number } | null {
    const [wx, wy] = this.canvas.toWorld(px, py);
    const leaf = this.leafAt(wx, wy);
    if (leaf >= 0) return { leaf };
    const branch = this.branchAt(wx, wy);
    return branch >= 0 ? { branch } : null;
  }

  private leafAt(wx: number, wy: number): number {
    // The nearest glyph (or dot) centre within half its size.
    let best = -1, bestD = Infinity;
    for (let l = 0; l < (this.tree?.leafCount ?? 0); ++l) {
      const d = Math.hypot(this.centres[2 * l] - wx, this.centres[2 * l + 1] - wy);
      if (d < this.sizes[l] * 0.5 && d < bestD) { bestD = d; best = l; }
    }
    return best;
  }

  // The node below the edge nearest (wx, wy) within 6 pixels, or -1.
  private branchAt(wx: number, wy: number): number {
    const t = this.tree;
    if (!t) return -1;
    let best = -1, bestD = 6 * this.canvas.worldPerPixel();
    const L = t.layout;
    for (let n = 0; n < t.nodeCount; ++n) {
      const p = t.parent[n];
      if (p < 0) continue;
      const ax = L[2 * p], ay = L[2 * p + 1], bx = L[2 * n], by = L[2 * n + 1];
      const vx = bx - ax, vy = by - ay, len2 = vx * vx + vy * vy || 1e-12;
      const s = Math.max(0, Math.min(1, ((wx - ax) * vx + (wy - ay) * vy) / len2));
      const d = Math.hypot(ax + s * vx - wx, ay + s * vy - wy);
      if (d < bestD) { bestD = d; best = n; }
    }
    return best;
  }

  private hover(wx: number, wy: number, px: number, py: number) {
    const leaf = this.leafAt(wx, wy);
    if (leaf < 0) { this.tooltip.hidden = true; return; }
    this.tooltip.hidden = false;
    this.tooltip.textContent = this.hooks.describeLeaf(leaf);
    this.tooltip.style.left = `${px + 14}px`; this.tooltip.style.top = `${py + 10}px`;
  }

  private click(wx: number, wy: number) {
    const leaf = this.leafAt(wx, wy);
    if (leaf >= 0) { this.markSubtree(leaf); this.hooks.onLeaf(leaf); return; }
    const node = this.branchAt(wx, wy);
    if (node >= 0) { this.markSubtree(node); this.hooks.onBranch(node); }
  }

  // Draws the edges below `node` (hung from the root) in the selection colour.
  markSubtree(node: number) {
    const t = this.tree!;
    const inside = new Uint8Array(t.nodeCount);
    inside[node] = 1;
    // Parents before children is not guaranteed: walk each node up until it meets `node` or the root.
    for (let n = 0; n < t.nodeCount; ++n) {
      let m = n;
      while (m >= 0 && m !== node) m = t.parent[m];
      if (m === node) inside[n] = 1;
    }
    const segments: number[] = [], L = t.layout;
    for (let n = 0; n < t.nodeCount; ++n) {
      const p = t.parent[n];
      if (inside[n] && p >= 0) segments.push(L[2 * n], L[2 * n + 1], L[2 * p], L[2 * p + 1]);
    }
    // Only where the old and the new selection lie is drawn again.
    const before = this.highlight?.segments.length ? boxOf(this.highlight.segments) : null;
    this.highlight = { segments, ...kSelected };
    this.restroke();
    for (const b of [before, segments.length ? boxOf(segments) : null]) if (b) this.canvas.invalidateBox(b[0], b[1], b[2], b[3]);
  }
}

// The box (x0, y0, x1, y1) of the points x, y in p[from, to).
function boxOf(p: ArrayLike<number>, from = 0, to = p.length): number[] {
  const b = [Infinity, Infinity, -Infinity, -Infinity];
  for (let k = from; k < to; k += 2) {
    b[0] = Math.min(b[0], p[k]); b[1] = Math.min(b[1], p[k + 1]);
    b[2] = Math.max(b[2], p[k]); b[3] = Math.max(b[3], p[k + 1]);
  }
  return b;
}

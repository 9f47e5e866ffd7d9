// The seed's center view (§5, Figure 28 middle): the selected exemplar in the middle, every other
// on a ring by its edge count from it; clicking a pose re-centres on it.
import { PanZoomCanvas } from './pan_zoom_canvas';
import { glyphSegments, glyphStrokes, kGlyphFloats } from './skeleton';
import { css } from './strokes';

const kRing = { colour: css([0.85, 0.84, 0.8]), width: 1 };

export class CenterView {
  readonly canvas: PanZoomCanvas;
  private centres = new Float32Array(0);
  private sizes = new Float32Array(0);
  private rings = new Map<number, number>();  // edge count -> poses drawn on that ring
  onPick: (leaf: number) => void = () => {};
  centre = -1;

  constructor(element: HTMLElement, private legend: HTMLElement) {
    this.canvas = new PanZoomCanvas(element, '#fbfaf7');
    this.canvas.onClick = (wx, wy) => {
      const leaf = this.leafAt(wx, wy);
      if (leaf >= 0 && leaf !== this.centre) this.onPick(leaf);
    };
  }

  // edgeCounts: CenterView's answer, per leaf; poses: 16 x 3 floats per leaf.
  show(centre: number, edgeCounts: Uint16Array, poses: Float32Array) {
    this.centre = centre;
    const n = edgeCounts.length;
    const byCount = new Map<number, number[]>();
    for (let l = 0; l < n; ++l) {
      if (l === centre) continue;
      const list = byCount.get(edgeCounts[l]) ?? [];
      list.push(l);
      byCount.set(edgeCounts[l], list);
    }
    const counts = [...byCount.keys()].sort((a, b) => a - b);
    this.centres = new Float32Array(2 * n);
    this.sizes = new Float32Array(n);
    this.rings.clear();
    const glyphs = new Float32Array(n * kGlyphFloats), ringLines: number[] = [];
    glyphSegments(glyphs, 0, poses, centre * 48, 0, 0, 0.9);
    let drawn = 1;
    this.sizes[centre] = 0.9;
    counts.forEach((count, i) => {
      const leaves = byCount.get(count)!, r = i + 1;
      this.rings.set(count, leaves.length);
      const size = Math.min(0.85, ((2 * Math.PI * r) / leaves.length) * 0.95);
      leaves.forEach((leaf, j) => {
        const a = (2 * Math.PI * j) / leaves.length + i * 0.37;
        const x = r * Math.cos(a), y = r * Math.sin(a);
        this.centres[2 * leaf] = x; this.centres[2 * leaf + 1] = y; this.sizes[leaf] = size;
        glyphSegments(glyphs, kGlyphFloats * drawn++, poses, leaf * 48, x, y, size);
      });
      for (let s = 0; s < 96; ++s) {
        const a0 = (2 * Math.PI * s) / 96, a1 = (2 * Math.PI * (s + 1)) / 96;
        ringLines.push(r * Math.cos(a0), r * Math.sin(a0), r * Math.cos(a1), r * Math.sin(a1));
      }
    });
    this.canvas.strokes = [{ segments: ringLines, ...kRing }, ...glyphStrokes(glyphs.subarray(0, drawn * kGlyphFloats), 1.25)];
    // The nearest rings first (the seed's focus); zoom out for the rest.
    const R = Math.min(counts.length, 4) + 0.6;
    this.canvas.fit(-R, R, -R, R);
    // One line: the ring count and the nearest rings; every ring's count on hover.
    const rings = counts.map((c) => `${c}: ${byCount.get(c)!.length}`);
    this.legend.textContent = `centre leaf ${centre}; ${counts.length} rings by edge count: ${rings.join(', ')}`;
    this.legend.title = this.legend.textContent;
  }

  // Poses drawn per ring, keyed by edge count (from what was laid out, not from the reply).
  ringCounts(): Record<number, number> {
    return Object.fromEntries(this.rings);
  }

  leafPage(leaf: number): [number, number] {
    return this.canvas.toPage(this.centres[2 * leaf], this.centres[2 * leaf + 1]);
  }

  private leafAt(wx: number, wy: number): number {
    let best = -1, bestD = Infinity;
    for (let l = 0; l < this.sizes.length; ++l) {
      const d = Math.hypot(this.centres[2 * l] - wx, this.centres[2 * l + 1] - wy);
      if (d < this.sizes[l] * 0.5 && d < bestD) { bestD = d; best = l; }
    }
    return best;
  }
}

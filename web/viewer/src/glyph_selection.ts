// Which leaves of the tree view get a glyph at the current zoom: greedily, the larger cluster
// first, each glyph whose box overlaps no glyph already chosen; the others are marked by a dot
// until zooming in makes room (glyphs grow slower than the zoom, so they part as it grows).
const kOffset = 0.55;  // a glyph's centre lies this many sizes out from its leaf, along its edge

export interface GlyphChoice { shown: Uint8Array; centres: Float32Array; }

// leafXY, dirXY: each leaf and the unit direction out of it along its edge; unitBoxes: each
// glyph's box (x0, y0, x1, y1) about its centre at size 1; priority: larger first; all: every leaf.
export function chooseGlyphs(leafXY: Float32Array, dirXY: Float32Array, unitBoxes: Float32Array,
                             priority: ArrayLike<number>, size: number, all = false): GlyphChoice {
  const n = leafXY.length / 2;
  const centres = new Float32Array(2 * n), shown = new Uint8Array(n);
  for (let i = 0; i < 2 * n; ++i) centres[i] = leafXY[i] + dirXY[i] * size * kOffset;
  const box = (l: number, k: number) => centres[2 * l + (k & 1)] + unitBoxes[4 * l + k] * size;
  const grid = new Map<number, number[]>();
  const cell = (x: number, y: number) => Math.floor(x / size) * 73856093 ^ Math.floor(y / size) * 19349663;
  const order = [...Array(n).keys()].sort((a, b) => priority[b] - priority[a] || a - b);
  for (const l of order) {
    const cx = centres[2 * l], cy = centres[2 * l + 1];
    let free = true;
    if (all) { shown[l] = 1; continue; }
    for (let di = -1; di <= 1 && free; ++di) for (let dj = -1; dj <= 1 && free; ++dj) {
      for (const m of grid.get(cell(cx + di * size, cy + dj * size)) ?? []) {
        if (box(l, 0) < box(m, 2) && box(m, 0) < box(l, 2) && box(l, 1) < box(m, 3) && box(m, 1) < box(l, 3)) { free = false; break; }
      }
    }
    if (!free) continue;
    shown[l] = 1;
    const k = cell(cx, cy);
    (grid.get(k) ?? grid.set(k, []).get(k)!).push(l);
  }
  return { shown, centres };
}

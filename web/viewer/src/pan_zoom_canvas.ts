// A 2-D canvas of line strokes in world coordinates that the mouse pans (drag) and zooms (wheel),
// drawing only when something changed; world <-> page coordinates for hit tests and tests.
// Plain Canvas 2-D, no WebGL: the tree and center views are flat line art, and a 2-D context costs
// nothing to make, so the first view waits for no graphics stack.
// The canvas is a bitmap twice the view's size around it, and a gesture only moves it (a wheel zoom
// scales it) by a CSS transform, which the compositor applies without drawing anything, however
// many glyphs the view holds; the bitmap is drawn again at full detail when the content changes,
// the view leaves it, or the wheel has been still for kSettleMs. The first draw fills only the
// visible middle of it, the rest follows when the page is idle.
import { Stroke, strokeAll, WorldToPixels } from './strokes';

const kSettleMs = 150;  // a wheel gesture ends when no wheel event came for this long

export class PanZoomCanvas {
  readonly domElement = document.createElement('canvas');
  strokes: Stroke[] = [];
  zoom = 1;
  x = 0;  // the world point at the view's centre
  y = 0;
  private halfHeight = 1;  // world units from the centre to the top edge at zoom 1
  private width = 1;  // the view's size in canvas pixels (the element's times the pixel ratio)
  private height = 1;
  // The browser's default (GPU-backed) 2-D canvas: on SwiftShader it stroked the first view 2-12
  // times faster than a CPU-backed one (willReadFrequently), which must be uploaded whole to be shown.
  private g = this.domElement.getContext('2d', { alpha: false })!;
  private drawn: WorldToPixels | null = null;  // where the bitmap was drawn; null: invalid
  partial = false;  // only the visible middle drawn so far (the margins wait for an idle moment)
  private dirty = true;
  private dirtyBox: number[] | null = null;  // world x0, y0, x1, y1 to draw again, the rest kept
  private settle = 0;  // the wheel's timer: full detail once it fires
  private drag: { x: number; y: number; moved: boolean } | null = null;
  layerDraws = 0;  // how often the strokes were drawn (the benchmark reports it)
  boxDraws = 0;  // how often only a part of the bitmap was
  strokeMs = 0;  // the last draw's time: glyphs placed for the zoom and strokes drawn
  onClick: (wx: number, wy: number) => void = () => {};
  onHover: (wx: number, wy: number, px: number, py: number) => void = () => {};
  onZoom: (zoom: number) => void = () => {};  // called before the strokes are drawn at a zoom

  constructor(readonly element: HTMLElement, private background: string) {
    Object.assign(this.domElement.style, { position: 'absolute', transformOrigin: '50% 50%', willChange: 'transform' });
    element.appendChild(this.domElement);
    new ResizeObserver(() => this.resize()).observe(element);
    this.resize();
    const c = element;
    c.addEventListener('pointerdown', (e) => { this.drag = { x: e.clientX, y: e.clientY, moved: false }; c.setPointerCapture(e.pointerId); });
    c.addEventListener('pointermove', (e) => {
      if (this.drag) {
        const dx = e.clientX - this.drag.x, dy = e.clientY - this.drag.y;
        if (Math.abs(dx) + Math.abs(dy) > 3 || this.drag.moved) {
          this.drag.moved = true;
          this.panPixels(dx, dy);
          this.drag.x = e.clientX; this.drag.y = e.clientY;
        }
      } else {
        const [wx, wy] = this.toWorld(e.clientX, e.clientY);
        this.onHover(wx, wy, e.clientX, e.clientY);
      }
    });
    c.addEventListener('pointerup', (e) => {
      const wasClick = this.drag && !this.drag.moved;
      this.drag = null;
      if (wasClick) { const [wx, wy] = this.toWorld(e.clientX, e.clientY); this.onClick(wx, wy); }
    });
    c.addEventListener('wheel', (e) => {
      e.preventDefault();
      const [wx, wy] = this.toWorld(e.clientX, e.clientY);
      this.zoom *= Math.exp(-e.deltaY * 0.0015);
      const [nx, ny] = this.toWorld(e.clientX, e.clientY);  // keep the point under the cursor
      this.x += wx - nx; this.y += wy - ny;
      this.dirty = true;
      clearTimeout(this.settle);
      this.settle = window.setTimeout(() => { this.settle = 0; this.dirty = true; }, kSettleMs);
    }, { passive: false });
    const loop = () => {
      if (this.dirty) { this.dirty = false; this.draw(); }
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  // The content changed: drawn again in full on the next frame.
  invalidate() { this.drawn = null; this.dirty = true; }

  // The content changed only within the world box: that part of the bitmap is drawn again on the
  // next frame, the rest kept (a selected branch re-strokes its corner, not 5,000 glyphs, whose
  // raster on a software GPU held the motion view's frames back for a second).
  invalidateBox(x0: number, y0: number, x1: number, y1: number) {
    const b = this.dirtyBox;
    this.dirtyBox = b ? [Math.min(b[0], x0), Math.min(b[1], y0), Math.max(b[2], x1), Math.max(b[3], y1)] : [x0, y0, x1, y1];
    this.dirty = true;
  }

  // Zooms about the view's centre, drawn in full on the next frame (as a settled wheel is).
  setZoom(zoom: number) { this.zoom = zoom; this.invalidate(); }

  // World to pixels of the view (the element's size times the pixel ratio).
  view(): WorldToPixels {
    const w = this.width, h = this.height;
    return { x: this.x, y: this.y, scale: (h / 2) * this.zoom / this.halfHeight, width: w, height: h };
  }

  draw() {
    const v = this.view(), d = this.drawn;
    const wheeling = this.settle !== 0;
    const stale = !d || (d.scale !== v.scale && !wheeling) ||
      Math.abs(v.x - d.x) * d.scale > v.width / 2 || Math.abs(v.y - d.y) * d.scale > v.height / 2;
    if (stale) this.drawBitmap(v, d === null);
    else if (this.partial) this.drawBitmap(v, false);
    else if (this.dirtyBox) this.drawBox(d!, this.dirtyBox);
    this.dirtyBox = null;
    this.place(v);
  }

  // Draws the strokes again within the world box `b` of the bitmap drawn at `d`: the box in whole
  // pixels, widened by the widest line and its antialiasing, so nothing it changed lies outside.
  private drawBox(d: WorldToPixels, b: number[]) {
    const dpr = window.devicePixelRatio, pad = Math.ceil(4 * dpr);
    const px = (wx: number) => d.width / 2 + (wx - d.x) * d.scale, py = (wy: number) => d.height / 2 - (wy - d.y) * d.scale;
    const x0 = Math.max(0, Math.floor(px(b[0])) - pad), x1 = Math.min(d.width, Math.ceil(px(b[2])) + pad);
    const y0 = Math.max(0, Math.floor(py(b[3])) - pad), y1 = Math.min(d.height, Math.ceil(py(b[1])) + pad);
    if (x1 <= x0 || y1 <= y0) return;
    strokeAll(this.g, this.strokes, d, this.background, dpr, [x0, y0, x1 - x0, y1 - y0]);
    ++this.boxDraws;
  }

  // Draws the strokes into the bitmap centred on the view: all of it, or (new content) only the
  // middle the view shows, the rest when the page is next idle or the view first moves.
  private drawBitmap(v: WorldToPixels, middleOnly: boolean) {
    const t0 = performance.now();
    this.onZoom(this.zoom);
    const full = { ...v, width: 2 * v.width, height: 2 * v.height };
    const clip = middleOnly ? [v.width / 2, v.height / 2, v.width, v.height] : [0, 0, full.width, full.height];
    strokeAll(this.g, this.strokes, full, this.background, window.devicePixelRatio, clip);
    this.drawn = full;
    this.partial = middleOnly;
    if (middleOnly) requestIdleCallback(() => { if (this.partial) this.dirty = true; }, { timeout: 300 });
    ++this.layerDraws;
    this.strokeMs = performance.now() - t0;
  }

  // The bitmap where it lies in the current view: moved, and scaled while the wheel turns.
  private place(v: WorldToPixels) {
    const d = this.drawn!, k = v.scale / d.scale, dpr = window.devicePixelRatio;
    // Whole pixels while only panning, so the moved bitmap stays sharp.
    const tx = Math.round((d.x - v.x) * v.scale) / dpr, ty = Math.round((v.y - d.y) * v.scale) / dpr;
    this.domElement.style.transform = k === 1 ? `translate(${tx}px, ${ty}px)` : `translate(${tx}px, ${ty}px) scale(${k})`;
  }

  panPixels(dx: number, dy: number) {
    const s = window.devicePixelRatio / this.view().scale;
    this.x -= dx * s; this.y += dy * s;
    this.dirty = true;
  }

  // Fits the world box [x0, x1] x [y0, y1] into the canvas.
  fit(x0: number, x1: number, y0: number, y1: number) {
    const r = this.element.getBoundingClientRect();
    const aspect = Math.max(r.width, 1) / Math.max(r.height, 1);
    const w = Math.max(x1 - x0, 1e-6), h = Math.max(y1 - y0, 1e-6);
    this.halfHeight = Math.max(h / 2, w / 2 / aspect) * 1.05;
    this.zoom = 1;
    this.x = (x0 + x1) / 2; this.y = (y0 + y1) / 2;
    this.invalidate();
  }

  private resize() {
    const r = this.element.getBoundingClientRect();
    if (r.width < 1 || r.height < 1) return;
    const dpr = window.devicePixelRatio;
    this.width = Math.round(r.width * dpr); this.height = Math.round(r.height * dpr);
    this.domElement.width = 2 * this.width; this.domElement.height = 2 * this.height;
    Object.assign(this.domElement.style, { width: `${(2 * this.width) / dpr}px`, height: `${(2 * this.height) / dpr}px`,
                                           left: `${-this.width / 2 / dpr}px`, top: `${-this.height / 2 / dpr}px` });
    this.invalidate();
  }

  toWorld(px: number, py: number): [number, number] {
    const r = this.element.getBoundingClientRect(), v = this.view(), dpr = window.devicePixelRatio;
    return [v.x + ((px - r.left) * dpr - v.width / 2) / v.scale, v.y - ((py - r.top) * dpr - v.height / 2) / v.scale];
  }

  toPage(wx: number, wy: number): [number, number] {
    const r = this.element.getBoundingClientRect(), v = this.view(), dpr = window.devicePixelRatio;
    return [r.left + ((wx - v.x) * v.scale + v.width / 2) / dpr, r.top + ((v.y - wy) * v.scale + v.height / 2) / dpr];
  }

  // World units per page pixel at the current zoom.
  worldPerPixel(): number { return window.devicePixelRatio / this.view().scale; }
}

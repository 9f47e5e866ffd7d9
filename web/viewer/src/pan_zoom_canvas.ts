// A three.js canvas with an orthographic camera that the mouse pans (drag) and zooms (wheel),
// drawing only when something changed; world <-> page coordinates for hit tests and tests.
// Once the view moves, the scene is drawn into a layer twice the view's size around it, and panning
// only moves that layer, so a pan frame costs one textured quad however many glyphs the scene
// holds; the layer is redrawn when the content or the zoom changes or the view leaves it.
import * as THREE from 'three';

export class PanZoomCanvas {
  readonly renderer: THREE.WebGLRenderer;
  readonly scene = new THREE.Scene();
  readonly camera = new THREE.OrthographicCamera(-1, 1, 1, -1, -10, 10);
  private dirty = true;
  private layer = new THREE.WebGLRenderTarget(1, 1, { minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter });
  private layerScene = new THREE.Scene();
  private layerQuad: THREE.Mesh;
  private layerValid = false;
  private layerZoom = 0;
  private layerX = 0;
  private layerY = 0;
  layerDraws = 0;
  private moved = false;  // whether the view was ever panned or zoomed (then the layer pays)  // how often the scene itself was drawn (the benchmark reports it)
  private drag: { x: number; y: number; moved: boolean } | null = null;
  onClick: (wx: number, wy: number) => void = () => {};
  onHover: (wx: number, wy: number, px: number, py: number) => void = () => {};
  onFrame: () => void = () => {};  // called before each draw (animations)
  onLayer: (zoom: number) => void = () => {};  // called before the layer is drawn again
  animating = false;

  constructor(readonly element: HTMLElement) {
    // No MSAA: thin lines read well without it, and software GL (SwiftShader) pays for every sample.
    this.renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio);
    this.renderer.setClearColor(0xfbfaf7);
    element.appendChild(this.renderer.domElement);
    this.layerQuad = new THREE.Mesh(new THREE.PlaneGeometry(1, 1), new THREE.MeshBasicMaterial({ map: this.layer.texture }));
    this.layerScene.add(this.layerQuad);
    new ResizeObserver(() => this.resize()).observe(element);
    const c = this.renderer.domElement;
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
      this.camera.zoom *= Math.exp(-e.deltaY * 0.0015);
      this.camera.updateProjectionMatrix();
      const [nx, ny] = this.toWorld(e.clientX, e.clientY);  // keep the point under the cursor
      this.camera.position.x += wx - nx; this.camera.position.y += wy - ny;
      this.dirty = this.moved = true;
    }, { passive: false });
    const loop = () => {
      if (this.dirty || this.animating) { this.onFrame(); this.draw(); this.dirty = false; }
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  // The content changed: the layer is drawn again.
  invalidate() { this.layerValid = false; this.dirty = true; }

  private draw() {
    // Drawn straight to the screen until the view first moves, and every frame while animating
    // (the scene changes each frame, a layer would only add a pass four times the view's size):
    // the first view needs no render target and no second shader program.
    if (this.animating || !this.moved) {
      this.onLayer(this.camera.zoom);
      this.renderer.render(this.scene, this.camera);
      return;
    }
    const size = this.renderer.getDrawingBufferSize(new THREE.Vector2());
    const viewW = (this.camera.right - this.camera.left) / this.camera.zoom;
    const viewH = (this.camera.top - this.camera.bottom) / this.camera.zoom;
    const p = this.camera.position;
    if (!this.layerValid || this.animating || this.camera.zoom !== this.layerZoom ||
        Math.abs(p.x - this.layerX) > viewW / 2 || Math.abs(p.y - this.layerY) > viewH / 2 ||
        this.layer.width !== 2 * size.x || this.layer.height !== 2 * size.y) {
      this.onLayer(this.camera.zoom);
      this.layer.setSize(2 * size.x, 2 * size.y);
      const c = new THREE.OrthographicCamera(-viewW, viewW, viewH, -viewH, -10, 10);
      c.position.set(p.x, p.y, 5);
      c.updateProjectionMatrix();
      this.renderer.setRenderTarget(this.layer);
      this.renderer.render(this.scene, c);
      this.renderer.setRenderTarget(null);
      this.layerQuad.position.set(p.x, p.y, 0);
      this.layerQuad.scale.set(2 * viewW, 2 * viewH, 1);
      this.layerValid = true; this.layerZoom = this.camera.zoom; this.layerX = p.x; this.layerY = p.y;
      ++this.layerDraws;
    }
    this.renderer.render(this.layerScene, this.camera);
  }

  panPixels(dx: number, dy: number) {
    const r = this.renderer.domElement.getBoundingClientRect();
    const sx = (this.camera.right - this.camera.left) / this.camera.zoom / r.width;
    const sy = (this.camera.top - this.camera.bottom) / this.camera.zoom / r.height;
    this.camera.position.x -= dx * sx; this.camera.position.y += dy * sy;
    this.dirty = this.moved = true;
  }

  // Fits the world box [x0, x1] x [y0, y1] into the canvas.
  fit(x0: number, x1: number, y0: number, y1: number) {
    const r = this.element.getBoundingClientRect();
    const aspect = Math.max(r.width, 1) / Math.max(r.height, 1);
    const w = Math.max(x1 - x0, 1e-6), h = Math.max(y1 - y0, 1e-6);
    const half = Math.max(h / 2, w / 2 / aspect) * 1.05;
    this.camera.left = -half * aspect; this.camera.right = half * aspect;
    this.camera.top = half; this.camera.bottom = -half;
    this.camera.zoom = 1;
    this.camera.position.set((x0 + x1) / 2, (y0 + y1) / 2, 5);
    this.camera.updateProjectionMatrix();
    this.invalidate();
  }

  private resize() {
    const r = this.element.getBoundingClientRect();
    if (r.width < 1 || r.height < 1) return;
    const oldAspect = (this.camera.right - this.camera.left) / (this.camera.top - this.camera.bottom);
    this.renderer.setSize(r.width, r.height, false);
    this.renderer.domElement.style.width = `${r.width}px`;
    this.renderer.domElement.style.height = `${r.height}px`;
    const aspect = r.width / r.height;
    this.camera.left *= aspect / oldAspect; this.camera.right *= aspect / oldAspect;
    this.camera.updateProjectionMatrix();
    this.invalidate();
  }

  toWorld(px: number, py: number): [number, number] {
    const r = this.renderer.domElement.getBoundingClientRect();
    const v = new THREE.Vector3(((px - r.left) / r.width) * 2 - 1, -((py - r.top) / r.height) * 2 + 1, 0);
    v.unproject(this.camera);
    return [v.x, v.y];
  }

  toPage(wx: number, wy: number): [number, number] {
    const r = this.renderer.domElement.getBoundingClientRect();
    const v = new THREE.Vector3(wx, wy, 0).project(this.camera);
    return [r.left + ((v.x + 1) / 2) * r.width, r.top + ((1 - v.y) / 2) * r.height];
  }

  // World units per page pixel at the current zoom.
  worldPerPixel(): number {
    const r = this.renderer.domElement.getBoundingClientRect();
    return (this.camera.top - this.camera.bottom) / this.camera.zoom / Math.max(r.height, 1);
  }
}

// Line segments (x, y, z per vertex) with vertex colours as one draw call.
export function lineSegments(positions: number[], colours: number[]): THREE.LineSegments {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(positions, 3));
  g.setAttribute('color', new THREE.Float32BufferAttribute(colours, 3));
  return new THREE.LineSegments(g, new THREE.LineBasicMaterial({ vertexColors: true }));
}

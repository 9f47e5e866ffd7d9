// The motion view's figures: up to 16 motions as animated 3-D stick figures side by side, played at
// the index's fps with play/pause and a frame scrubber.
import * as THREE from 'three';
import { kMaxFigures } from './motion_panel';
import { kBoneColours, kBones } from './skeleton';

// Metres between neighbouring figures on the floor grid.
const kSpacing = 1.5;

export interface PlayedMotion { label: string; frames: Float32Array; }  // frames x 16 x 3

export class MotionPlayer {
  readonly renderer: THREE.WebGLRenderer;
  private scene = new THREE.Scene();
  private camera = new THREE.PerspectiveCamera(35, 1, 0.1, 100);
  private figures: { line: THREE.LineSegments; frames: Float32Array; count: number }[] = [];
  private labels: HTMLElement[] = [];
  private playing = true;
  private frame = 0;        // the scrubber's frame
  private last = performance.now();
  private fps = 30;
  private longest = 1;
  private grid = { width: 0, depth: 0 };  // the figures' floor grid, metres
  private dirty = true;
  framesDrawn = 0;          // for the benchmark and tests

  constructor(private element: HTMLElement, private scrubber: HTMLInputElement,
              private playButton: HTMLButtonElement) {
    this.renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
    this.renderer.setClearColor(0xf4f2ec);
    element.appendChild(this.renderer.domElement);
    const grid = new THREE.GridHelper(40, 40, 0xcfcac0, 0xe2ded5);
    this.scene.add(grid);
    new ResizeObserver(() => this.resize()).observe(element);
    playButton.onclick = () => this.setPlaying(!this.playing);
    scrubber.oninput = () => { this.setPlaying(false); this.frame = Number(scrubber.value); this.dirty = true; };
    const loop = (now: number) => {
      const dt = (now - this.last) / 1000;
      this.last = now;
      const advance = this.playing && this.figures.length > 0;
      if (advance) {
        this.frame = (this.frame + dt * this.fps) % this.longest;
        this.scrubber.value = String(Math.floor(this.frame));
      }
      // Paused or empty, nothing is drawn until something changes.
      if (advance || this.dirty) { this.draw(); this.dirty = false; }
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  setPlaying(on: boolean) {
    this.playing = on;
    this.playButton.textContent = on ? 'pause' : 'play';
  }

  isPlaying() { return this.playing; }
  figureCount() { return this.figures.length; }

  show(motions: PlayedMotion[], fps: number) {
    for (const f of this.figures) { this.scene.remove(f.line); f.line.geometry.dispose(); }
    for (const l of this.labels) l.remove();
    this.figures = []; this.labels = [];
    this.fps = fps;
    const shown = motions.slice(0, kMaxFigures);
    const cols = Math.ceil(Math.sqrt(shown.length || 1));
    shown.forEach((m, i) => {
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.Float32BufferAttribute(new Float32Array(kBones.length * 6), 3));
      const colours: number[] = [];
      for (const c of kBoneColours) colours.push(...c, ...c);
      g.setAttribute('color', new THREE.Float32BufferAttribute(colours, 3));
      const line = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ vertexColors: true }));
      line.position.set((i % cols) * kSpacing, 0, -Math.floor(i / cols) * kSpacing);
      line.frustumCulled = false;
      this.scene.add(line);
      this.figures.push({ line, frames: m.frames, count: m.frames.length / 48 });
      const label = document.createElement('div');
      label.className = 'figure-label';
      label.textContent = m.label;
      this.element.appendChild(label);
      this.labels.push(label);
    });
    this.longest = Math.max(1, ...this.figures.map((f) => f.count));
    this.scrubber.max = String(this.longest - 1);
    this.frame = 0;
    const rows = Math.ceil(shown.length / cols);
    this.grid = { width: (cols - 1) * kSpacing, depth: (rows - 1) * kSpacing };
    this.resize();
    this.dirty = true;
  }

  private draw() {
    const f0 = Math.floor(this.frame);
    for (const f of this.figures) {
      const k = Math.min(f0, f.count - 1) * 48;
      const attr = f.line.geometry.getAttribute('position') as THREE.BufferAttribute;
      const a = attr.array as Float32Array;
      kBones.forEach(([i, j], b) => {
        // Normalized poses stand on the root at the origin: lift by the standard leg length.
        a[6 * b] = f.frames[k + 3 * i]; a[6 * b + 1] = f.frames[k + 3 * i + 1] + 0.95; a[6 * b + 2] = f.frames[k + 3 * i + 2];
        a[6 * b + 3] = f.frames[k + 3 * j]; a[6 * b + 4] = f.frames[k + 3 * j + 1] + 0.95; a[6 * b + 5] = f.frames[k + 3 * j + 2];
      });
      attr.needsUpdate = true;
    }
    this.renderer.render(this.scene, this.camera);
    ++this.framesDrawn;
    // Labels follow their figures' heads.
    const r = this.renderer.domElement.getBoundingClientRect(), e = this.element.getBoundingClientRect();
    this.figures.forEach((f, i) => {
      const v = new THREE.Vector3(0, 2.0, 0).applyMatrix4(f.line.matrixWorld).project(this.camera);
      this.labels[i].style.left = `${r.left - e.left + ((v.x + 1) / 2) * r.width}px`;
      this.labels[i].style.top = `${r.top - e.top + ((1 - v.y) / 2) * r.height}px`;
    });
  }

  private resize() {
    const r = this.element.getBoundingClientRect();
    if (r.width < 1 || r.height < 1) return;
    this.renderer.setSize(r.width, r.height);
    this.camera.aspect = r.width / r.height;
    this.camera.updateProjectionMatrix();
    this.aim();
    this.dirty = true;
  }

  // The camera in front of the grid and well above it, so that each row stands higher on screen
  // than the one before it (a low camera stacked them, labels too), far enough back that every
  // figure (about 0.8 m wide, its label up to 1.8 m, and 1.9 m tall with it) fits the pane.
  private aim() {
    const { width, depth } = this.grid;
    const centre = new THREE.Vector3(width / 2, 0.8, -depth / 2);
    const direction = new THREE.Vector3(0.18, 0.55, 0.82).normalize();
    const halfHeight = Math.tan(THREE.MathUtils.degToRad(this.camera.fov / 2));
    const halfWidth = halfHeight * this.camera.aspect;
    // Seen from above, the grid's depth shows foreshortened by the camera's elevation; the front
    // row, nearer by half the depth, is the widest on screen.
    const across = width + 1.8, up = depth * direction.y + 2.2;
    const distance = 1.1 * Math.max(across / 2 / halfWidth + (depth / 2) * direction.z,
                                    up / 2 / halfHeight);
    this.camera.position.copy(centre).addScaledVector(direction, distance);
    this.camera.lookAt(centre);
  }
}

// A dropped motion file's 16-joint positions at the file's own rate (Y up, any unit: the daemon's
// Knn WindowQuery resamples and normalizes them as the builder did), and its query window.
export interface ExampleMotion { fps: number; frames: number; positions: Float32Array; }  // frames x 16 x 3

// The window of `windowFrames` index frames centred on index frame `frame` (at `indexFps`), in the
// file's own frames, the ends padded by repetition: as `posetree knn --file` takes it.
export function windowAround(m: ExampleMotion, frame: number, windowFrames: number, indexFps: number): Float32Array {
  const half = Math.floor((Math.max(1, Math.round((windowFrames * m.fps) / indexFps))) / 2);
  const centre = Math.round((frame * m.fps) / indexFps);
  const out = new Float32Array((2 * half + 1) * 48);
  for (let t = -half; t <= half; ++t) {
    const f = Math.max(0, Math.min(m.frames - 1, centre + t));
    out.set(m.positions.subarray(f * 48, (f + 1) * 48), (t + half) * 48);
  }
  return out;
}

// The 16-joint model (README, "The 16-joint model") and pose glyphs: a pose's bones as 2-D line
// segments seen from a three-quarter view, coloured by side.
import { css, Stroke } from './strokes';

export const kJoints = 16;
// Bones as joint pairs: trunk, left arm, right arm, left leg, right leg.
export const kBones: [number, number][] = [
  [0, 1], [1, 2], [2, 3],
  [2, 4], [4, 5], [5, 6],
  [2, 7], [7, 8], [8, 9],
  [0, 10], [10, 11], [11, 12],
  [0, 13], [13, 14], [14, 15],
];
const kLeft = [0.16, 0.38, 0.85], kRight = [0.85, 0.2, 0.16], kTrunk = [0.15, 0.15, 0.15];
// Bone b's side: 0 trunk, 1 left, 2 right.
export const boneSide = (b: number) => (b < 3 ? 0 : b < 6 || (b >= 9 && b < 12) ? 1 : 2);
const kSideColours = [kTrunk, kLeft, kRight];
export const kBoneColours: number[][] = kBones.map((_, b) => kSideColours[boneSide(b)]);
export const kGlyphFloats = 4 * kBones.length;  // a glyph's segments, x0, y0, x1, y1 each

// Three-quarter view: the person faces +z; turn 40 degrees about Y, look 15 degrees down.
const yaw = (40 * Math.PI) / 180, pitch = (15 * Math.PI) / 180;
const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);

export function projectThreeQuarter(x: number, y: number, z: number): [number, number] {
  const xr = cy * x + sy * z, zr = -sy * x + cy * z;
  return [xr, cp * y - sp * zr];
}

// Pose `p` (16 x 3 floats at `offset`) as 15 segments (x0, y0, x1, y1 each) written at `at` into
// `out`, 1.8 m tall scaled to `size`, centred at (cx, cy).
export function glyphSegments(out: Float32Array, at: number, p: Float32Array, offset: number,
                              cx: number, cy0: number, size: number) {
  const s = size / 1.8;
  // The pose's root is at the origin (normalized); lift it so the glyph's middle is its centre.
  for (let b = 0; b < kBones.length; ++b) {
    const [i, j] = kBones[b];
    const a = projectThreeQuarter(p[offset + 3 * i], p[offset + 3 * i + 1], p[offset + 3 * i + 2]);
    const c = projectThreeQuarter(p[offset + 3 * j], p[offset + 3 * j + 1], p[offset + 3 * j + 2]);
    const k = at + 4 * b;
    out[k] = cx + a[0] * s; out[k + 1] = cy0 + (a[1] + 0.05) * s; out[k + 2] = cx + c[0] * s; out[k + 3] = cy0 + (c[1] + 0.05) * s;
  }
}

// Glyphs (kGlyphFloats each) as three strokes, one per side's colour.
export function glyphStrokes(glyphs: Float32Array, width: number): Stroke[] {
  const sides: number[][] = [[], [], []];
  for (let g = 0; g < glyphs.length; g += kGlyphFloats)
    for (let b = 0; b < kBones.length; ++b)
      for (let k = 0; k < 4; ++k) sides[boneSide(b)].push(glyphs[g + 4 * b + k]);
  return sides.map((segments, side) => ({ segments, colour: css(kSideColours[side]), width }));
}

// The 16-joint model (README, "The 16-joint model") and pose glyphs: a pose's bones as 2-D line
// segments seen from a three-quarter view, coloured by side.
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
export const kBoneColours: number[][] = kBones.map((_, i) =>
  i < 3 ? kTrunk : i < 6 ? kLeft : i < 9 ? kRight : i < 12 ? kLeft : kRight);

// Three-quarter view: the person faces +z; turn 40 degrees about Y, look 15 degrees down.
const yaw = (40 * Math.PI) / 180, pitch = (15 * Math.PI) / 180;
const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);

export function projectThreeQuarter(x: number, y: number, z: number): [number, number] {
  const xr = cy * x + sy * z, zr = -sy * x + cy * z;
  return [xr, cp * y - sp * zr];
}

// Appends pose `p` (16 x 3 floats at `offset`) as 15 segments, 1.8 m tall scaled to `size`,
// centred at (cx, cy), into positions (x, y, z per vertex) and colours.
export function appendGlyph(out: number[], colours: number[], p: Float32Array, offset: number,
                            cx: number, cy0: number, size: number, z = 0) {
  const s = size / 1.8;
  // The pose's root is at the origin (normalized); lift it so the glyph's middle is its centre.
  for (let b = 0; b < kBones.length; ++b) {
    const [i, j] = kBones[b];
    const a = projectThreeQuarter(p[offset + 3 * i], p[offset + 3 * i + 1], p[offset + 3 * i + 2]);
    const c = projectThreeQuarter(p[offset + 3 * j], p[offset + 3 * j + 1], p[offset + 3 * j + 2]);
    out.push(cx + a[0] * s, cy0 + (a[1] + 0.05) * s, z, cx + c[0] * s, cy0 + (c[1] + 0.05) * s, z);
    colours.push(...kBoneColours[b], ...kBoneColours[b]);
  }
}

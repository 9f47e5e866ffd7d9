// 3 x 3 rotation matrices (row-major, 9 numbers) for the ASF/AMC forward kinematics, computed as
// posetree's importer computes them (posetree/import/rotation.h).
export type Mat3 = number[];
export type Vec3 = [number, number, number];

export const identity3 = (): Mat3 => [1, 0, 0, 0, 1, 0, 0, 0, 1];

export function mul3(a: Mat3, b: Mat3): Mat3 {
  const r = new Array(9).fill(0);
  for (let i = 0; i < 3; ++i) for (let k = 0; k < 3; ++k) for (let j = 0; j < 3; ++j) r[3 * i + j] += a[3 * i + k] * b[3 * k + j];
  return r;
}

export const transpose3 = (a: Mat3): Mat3 => [a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]];

export const apply3 = (a: Mat3, v: Vec3): Vec3 => [
  a[0] * v[0] + a[1] * v[1] + a[2] * v[2], a[3] * v[0] + a[4] * v[1] + a[5] * v[2], a[6] * v[0] + a[7] * v[1] + a[8] * v[2]];

// A right-handed rotation by `radians` about axis 0 (x), 1 (y) or 2 (z).
export function axisRotation(axis: number, radians: number): Mat3 {
  const c = Math.cos(radians), s = Math.sin(radians), r = identity3();
  const a = (axis + 1) % 3, b = (axis + 2) % 3;
  r[3 * a + a] = c; r[3 * a + b] = -s; r[3 * b + a] = s; r[3 * b + b] = c;
  return r;
}

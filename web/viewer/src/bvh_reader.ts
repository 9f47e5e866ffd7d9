// Query by example: a BVH file read in the browser into the 16-joint positions the daemon's Knn
// WindowQuery takes (Y up, any unit; the daemon resamples and normalizes as the builder did).
// Joints are found by the names of CMU's two BVH conversions and common rig names.

import type { ExampleMotion } from './example_motion';

interface BvhJoint { name: string; parent: number; offset: number[]; channels: string[]; }

// Candidate source names per 16-joint, first match wins (CMU Daz, CMU Motionbuilder, common).
const kNames: string[][] = [
  ['hip', 'Hips', 'hips', 'pelvis', 'Pelvis', 'root'],
  ['chest', 'Spine', 'Chest', 'spine', 'Spine1'],
  ['neck', 'Neck', 'neck'],
  ['head', 'Head', 'head'],
  ['lShldr', 'LeftArm', 'LeftUpperArm', 'l_upperarm', 'upperarm_l'],
  ['lForeArm', 'LeftForeArm', 'LeftLowerArm', 'l_forearm', 'lowerarm_l'],
  ['lHand', 'LeftHand', 'l_hand', 'hand_l'],
  ['rShldr', 'RightArm', 'RightUpperArm', 'r_upperarm', 'upperarm_r'],
  ['rForeArm', 'RightForeArm', 'RightLowerArm', 'r_forearm', 'lowerarm_r'],
  ['rHand', 'RightHand', 'r_hand', 'hand_r'],
  ['lThigh', 'LeftUpLeg', 'LeftUpperLeg', 'l_thigh', 'thigh_l'],
  ['lShin', 'LeftLeg', 'LeftLowerLeg', 'l_calf', 'calf_l'],
  ['lFoot', 'LeftFoot', 'l_foot', 'foot_l'],
  ['rThigh', 'RightUpLeg', 'RightUpperLeg', 'r_thigh', 'thigh_r'],
  ['rShin', 'RightLeg', 'RightLowerLeg', 'r_calf', 'calf_r'],
  ['rFoot', 'RightFoot', 'r_foot', 'foot_r'],
];

type Mat = number[];  // 4 x 4, column-major
const mul = (a: Mat, b: Mat): Mat => {
  const r = new Array(16).fill(0);
  for (let c = 0; c < 4; ++c) for (let k = 0; k < 4; ++k) for (let i = 0; i < 4; ++i) r[c * 4 + i] += a[k * 4 + i] * b[c * 4 + k];
  return r;
};
const translate = (x: number, y: number, z: number): Mat => [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, x, y, z, 1];
function rotate(axis: string, deg: number): Mat {
  const a = (deg * Math.PI) / 180, c = Math.cos(a), s = Math.sin(a);
  if (axis === 'X') return [1, 0, 0, 0, 0, c, s, 0, 0, -s, c, 0, 0, 0, 0, 1];
  if (axis === 'Y') return [c, 0, -s, 0, 0, 1, 0, 0, s, 0, c, 0, 0, 0, 0, 1];
  return [c, s, 0, 0, -s, c, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
}

// Errors name the file and the line of the token they are about ("07_01.bvh:12: ...").
export function readBvh(text: string, file: string): ExampleMotion {
  const tokens: string[] = [], lines: number[] = [];
  let line = 1;
  for (const m of text.matchAll(/[^\s]+|\n/g)) {
    if (m[0] === '\n') ++line;
    else { tokens.push(m[0]); lines.push(line); }
  }
  let at = 0;
  const fail = (what: string) => new Error(`${file}:${lines[Math.max(0, Math.min(at, tokens.length) - 1)] ?? 1}: BVH: ${what}`);
  const next = () => { if (at >= tokens.length) throw fail('the file ends early'); return tokens[at++]; };
  const number = () => { const t = next(), v = Number(t); if (!Number.isFinite(v)) throw fail(`"${t}" is not a number`); return v; };
  if (next() !== 'HIERARCHY') throw fail('the file does not start with HIERARCHY');
  const joints: BvhJoint[] = [];
  const stack: number[] = [];
  let channelCount = 0;
  for (;;) {
    const t = next();
    if (t === 'ROOT' || t === 'JOINT' || t === 'End') {
      const name = t === 'End' ? `${joints[stack[stack.length - 1]]?.name}_end` : next();
      if (t === 'End') next();  // "Site"
      if (next() !== '{') throw fail(`expected { after ${name}`);
      joints.push({ name, parent: stack.length ? stack[stack.length - 1] : -1, offset: [0, 0, 0], channels: [] });
      stack.push(joints.length - 1);
    } else if (t === 'OFFSET') {
      joints[stack[stack.length - 1]].offset = [number(), number(), number()];
    } else if (t === 'CHANNELS') {
      const n = number();
      for (let i = 0; i < n; ++i) joints[stack[stack.length - 1]].channels.push(next());
      channelCount += n;
    } else if (t === '}') {
      stack.pop();
    } else if (t === 'MOTION') {
      break;
    } else {
      throw fail(`unexpected "${t}" in the hierarchy`);
    }
  }
  if (next() !== 'Frames:') throw fail('expected Frames:');
  const frames = number();
  if (next() !== 'Frame' || next() !== 'Time:') throw fail('expected Frame Time:');
  const frameTime = number();
  if (!(frames >= 1 && frames <= 1e6) || !(frameTime > 0)) throw fail('bad frame count or frame time');
  const map = kNames.map((names) => {
    for (const n of names) { const j = joints.findIndex((x) => x.name === n || x.name.endsWith(':' + n)); if (j >= 0) return j; }
    return -1;
  });
  const missing = map.map((j, i) => (j < 0 ? kNames[i][1] : '')).filter((x) => x);
  if (missing.length) throw new Error(`${file}: BVH: no joint for ${missing.join(', ')} (joints: ${joints.map((j) => j.name).join(' ')})`);
  const positions = new Float32Array(frames * 48);
  const world: Mat[] = new Array(joints.length);
  for (let f = 0; f < frames; ++f) {
    for (let j = 0; j < joints.length; ++j) {
      const joint = joints[j];
      const o = [...joint.offset];
      let rotation = translate(0, 0, 0);
      for (const ch of joint.channels) {
        const v = number();
        if (ch.endsWith('position')) o['XYZ'.indexOf(ch[0])] = v;
        else rotation = mul(rotation, rotate(ch[0], v));
      }
      const local = mul(translate(o[0], o[1], o[2]), rotation);
      world[j] = joint.parent >= 0 ? mul(world[joint.parent], local) : local;
    }
    for (let k = 0; k < 16; ++k) {
      const m = world[map[k]];
      positions.set([m[12], m[13], m[14]], f * 48 + 3 * k);
    }
  }
  void channelCount;
  return { fps: 1 / frameTime, frames, positions };
}

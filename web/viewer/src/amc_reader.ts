// AMC motions over their ASF skeleton, read in the browser into the 16-joint positions the daemon's
// Knn WindowQuery takes, by the forward kinematics of posetree's importer
// (index/import/src/amc_reader.cpp): a joint is its bone's start, in the ASF's units, Y up.
import { AsfSkeleton, Dof, kDegrees, tokenLines } from './asf_reader';
import type { ExampleMotion } from './example_motion';
import { Mat3, Vec3, apply3, axisRotation, identity3, mul3, transpose3 } from './mat3';

// The 16 joints' bones in a CMU ASF, as posetree's built-in "CMU ASF" joint map names them.
const kAsfJoints = ['root', 'thorax', 'lowerneck', 'head', 'lhumerus', 'lradius', 'lwrist', 'rhumerus',
                    'rradius', 'rwrist', 'lfemur', 'ltibia', 'lfoot', 'rfemur', 'rtibia', 'rfoot'];
// AMC files carry no frame rate; CMU's is 120 (posetree-build import's --amc-fps default).
export const kAmcFps = 120;
const kMaxFrames = 1e6;

// Rotation and translation of one bone's dof values (rotations about fixed axes, in dof order).
function applyDofs(dofs: Dof[], v: number[], scale: number) {
  let rotation = identity3();
  const translation = [0, 0, 0];
  let extra = 0;
  dofs.forEach((d, i) => {
    if (d === Dof.L) extra = v[i];
    else if (d >= Dof.Rx) rotation = mul3(axisRotation(d - Dof.Rx, v[i] * scale), rotation);
    else translation[d] = v[i];
  });
  return { rotation, translation, extra };
}

// The 16 joints' indices into [root, bones...], or an error naming the ones the skeleton lacks.
function jointSlots(asf: AsfSkeleton): number[] {
  const slots = kAsfJoints.map((n) => (n === 'root' ? 0 : asf.bones.findIndex((b) => b.name.toLowerCase() === n) + 1));
  const missing = kAsfJoints.filter((_, k) => slots[k] <= 0 && k > 0);
  if (missing.length)
    throw new Error(`${asf.file}: the skeleton has no bone ${missing.join(', ')}, which the 16-joint model needs ` +
                    `(it reads CMU's ASF bones: ${kAsfJoints.join(' ')}; this one has ${asf.bones.map((b) => b.name).join(' ')})`);
  return slots;
}

export function readAmc(text: string, file: string, asf: AsfSkeleton): ExampleMotion {
  const slots = jointSlots(asf);
  const n = asf.bones.length;
  const values: number[][] = [asf.rootOrder.map(() => 0), ...asf.bones.map((b) => b.dofs.map(() => 0))];
  const lookup = new Map(asf.bones.map((b, i) => [b.name.toLowerCase(), i + 1]));
  lookup.set('root', 0);
  let scale = asf.degrees ? kDegrees : 1, line = 0, number = 0, inFrame = false;
  const seen = new Array(n + 1).fill(false);
  const out: number[] = [];
  const fail = (what: string) => new Error(`${file}:${line}: ${what}`);
  const endFrame = () => {
    const lacking = values.findIndex((v, b) => v.length > 0 && !seen[b]);
    if (lacking >= 0) throw fail(`frame ${number} lacks bone '${lacking === 0 ? 'root' : asf.bones[lacking - 1].name}'`);
    out.push(...framePositions(asf, values, scale, slots));
  };
  for (const [tok, at] of tokenLines(text)) {
    line = at;
    if (tok[0].startsWith(':')) {
      if (/^:radians$/i.test(tok[0])) scale = 1;
      if (/^:degrees$/i.test(tok[0])) scale = kDegrees;
      continue;
    }
    if (tok.length === 1) {
      const f = Number(tok[0]);
      if (!Number.isInteger(f) || f < 0 || f > kMaxFrames) throw fail(`'${tok[0]}' is not a frame number`);
      if (inFrame) {
        endFrame();
        if (f !== number + 1) throw fail(`frame ${tok[0]} follows frame ${number} (frames must be consecutive)`);
      }
      number = f; inFrame = true; seen.fill(false);
      continue;
    }
    if (!inFrame) throw fail('bone values before the first frame number');
    const b = lookup.get(tok[0].toLowerCase());
    if (b === undefined) throw fail(`unknown bone '${tok[0]}' (not in ${asf.file})`);
    if (tok.length - 1 !== values[b].length)
      throw fail(`bone '${tok[0]}' has ${tok.length - 1} values, its dof list in the ASF has ${values[b].length}`);
    if (seen[b]) throw fail(`bone '${tok[0]}' given twice in one frame`);
    seen[b] = true;
    for (let i = 1; i < tok.length; ++i) {
      const v = Number(tok[i]);
      if (!Number.isFinite(v)) throw fail(`'${tok[i]}' is not a number`);
      values[b][i - 1] = v;
    }
  }
  if (!inFrame) throw new Error(`${file}: no frames (is it an AMC file?)`);
  try { endFrame(); } catch (e) { throw new Error(`${(e as Error).message} (truncated file?)`); }
  return { fps: kAmcFps, frames: out.length / 48, positions: Float32Array.from(out) };
}

// Forward kinematics of one frame's values; the 16 joints' positions (each its bone's start).
function framePositions(asf: AsfSkeleton, values: number[][], scale: number, slots: number[]): number[] {
  const root = applyDofs(asf.rootOrder, values[0], scale);
  const rootRotation = mul3(asf.rootOrientation, root.rotation);
  const rootPosition: Vec3 = [0, 1, 2].map((k) => asf.rootPosition[k] + root.translation[k]) as Vec3;
  const starts: Vec3[] = [rootPosition], rotations: Mat3[] = [], ends: Vec3[] = [];
  asf.bones.forEach((bone, b) => {
    const { rotation, translation, extra } = applyDofs(bone.dofs, values[b + 1], scale);
    const parentRotation = bone.parent < 0 ? rootRotation : rotations[bone.parent];
    const start = bone.parent < 0 ? rootPosition : ends[bone.parent];
    rotations[b] = mul3(mul3(mul3(parentRotation, bone.axis), rotation), transpose3(bone.axis));
    const d = apply3(rotations[b], [0, 1, 2].map((k) => bone.direction[k] * (bone.length + extra) + translation[k]) as Vec3);
    ends[b] = [start[0] + d[0], start[1] + d[1], start[2] + d[2]];
    starts[b + 1] = start;
  });
  return slots.flatMap((s) => starts[s]);
}

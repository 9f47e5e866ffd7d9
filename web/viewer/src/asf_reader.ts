// Acclaim ASF skeletons (CMU's original format), read in the browser as posetree's importer reads
// them (index/import/src/asf_reader.cpp): bones ordered parent-first, each bone's axis as a matrix.
import { Mat3, Vec3, axisRotation, identity3, mul3 } from './mat3';

// Degrees of freedom in AMC value order: translations, rotations, and a length change.
export enum Dof { Tx, Ty, Tz, Rx, Ry, Rz, L }
const kDofNames = ['tx', 'ty', 'tz', 'rx', 'ry', 'rz', 'l'];

export interface AsfBone { name: string; parent: number; direction: Vec3; length: number; axis: Mat3; dofs: Dof[]; }
export interface AsfSkeleton {
  file: string; degrees: boolean; rootOrder: Dof[]; rootPosition: Vec3; rootOrientation: Mat3;
  bones: AsfBone[];  // parents precede children; parent -1 is the root
}

const kMaxBones = 1024;
export const kDegrees = Math.PI / 180;

// Lines without comments, split into tokens at blanks and commas (as text_input.h splits them),
// with their 1-based numbers.
export function* tokenLines(text: string): Generator<[string[], number]> {
  const lines = text.split(/\r?\n|\r/);
  for (let i = 0; i < lines.length; ++i) {
    const tokens = lines[i].replace(/#.*/, '').split(/[\s,]+/).filter((t) => t.length);
    if (tokens.length) yield [tokens, i + 1];
  }
}

// Rotations about fixed axes applied in the order the letters are written ("XYZ": x first).
function eulerInOrder(order: string, values: number[], scale: number, fail: (what: string) => Error): Mat3 {
  if (!/^[xyz]{3}$/i.test(order)) throw fail(`bad rotation order '${order}'`);
  let r = identity3();
  for (let i = 0; i < 3; ++i) r = mul3(axisRotation('XYZ'.indexOf(order[i].toUpperCase()), values[i] * scale), r);
  return r;
}

interface PendingBone { bone: AsfBone; line: number; axisValues: number[]; axisOrder: string; axisLine: number; }

export function readAsf(text: string, file: string): AsfSkeleton {
  let line = 0;
  const fail = (what: string, at = line) => new Error(`${file}:${at}: ${what}`);
  const number = (t: string | undefined) => {
    const v = Number(t);
    if (t === undefined || !Number.isFinite(v)) throw fail(t === undefined ? 'missing value' : `'${t}' is not a number`);
    return v;
  };
  const vector = (tok: string[], first: number): Vec3 => [number(tok[first]), number(tok[first + 1]), number(tok[first + 2])];
  const dof = (t: string) => {
    const d = kDofNames.indexOf(t.toLowerCase());
    if (d < 0) throw fail(`unknown dof '${t}'`);
    return d as Dof;
  };
  const skeleton: AsfSkeleton = { file, degrees: true, rootOrder: [], rootPosition: [0, 0, 0], rootOrientation: identity3(), bones: [] };
  const pending: PendingBone[] = [];
  const links: [string[], number][] = [];
  let rootAxis = { values: [0, 0, 0], order: 'XYZ', line: 0 };
  let section = '', open: PendingBone | null = null, hierarchyDone = false;
  for (const [tok, at] of tokenLines(text)) {
    line = at;
    const key = tok[0].toLowerCase();
    if (key.startsWith(':')) {
      if (![':units', ':root', ':bonedata', ':hierarchy', ':documentation', ':version', ':name', ':skin'].includes(key))
        throw fail(`unknown ASF keyword '${tok[0]}'`);
      section = key;
    } else if (section === ':units') {
      if (key === 'angle' && !/^(deg|rad)$/i.test(tok[1] ?? '')) throw fail(`units angle must be 'deg' or 'rad', not '${tok[1] ?? ''}'`);
      if (key === 'angle') skeleton.degrees = tok[1].toLowerCase() === 'deg';
      if (key === 'length' && !(number(tok[1]) > 0)) throw fail('units length must be positive');
    } else if (section === ':root') {
      if (key === 'order') skeleton.rootOrder = tok.slice(1).map((t) => { const d = dof(t); if (d === Dof.L) throw fail(`bad root order token '${t}'`); return d; });
      else if (key === 'axis') rootAxis = { ...rootAxis, order: tok[1] ?? '', line };
      else if (key === 'position') skeleton.rootPosition = vector(tok, 1);
      else if (key === 'orientation') rootAxis = { ...rootAxis, values: vector(tok, 1), line };
    } else if (section === ':bonedata') {
      if (key === 'begin') {
        if (open) throw fail("'begin' inside a bone block");
        if (pending.length >= kMaxBones) throw fail('too many bones');
        open = { bone: { name: '', parent: -1, direction: [0, 0, 0], length: 0, axis: identity3(), dofs: [] },
                 line, axisValues: [0, 0, 0], axisOrder: 'XYZ', axisLine: line };
        pending.push(open);
        continue;
      }
      if (!open) throw fail(`'${tok[0]}' outside a bone's begin/end block`);
      const bone = open.bone;
      if (key === 'end') {
        if (!bone.name) throw fail('bone without a name');
        if (pending.slice(0, -1).some((p) => p.bone.name.toLowerCase() === bone.name.toLowerCase())) throw fail(`duplicate bone '${bone.name}'`);
        open = null;
      } else if (key === 'name') {
        if (!tok[1]) throw fail('bone name missing');
        if (tok[1].toLowerCase() === 'root') throw fail("a bone cannot be named 'root'");
        bone.name = tok[1];
      } else if (key === 'direction') {
        const d = vector(tok, 1), norm = Math.hypot(...d);
        bone.direction = norm > 0 ? [d[0] / norm, d[1] / norm, d[2] / norm] : d;
      } else if (key === 'length') {
        bone.length = number(tok[1]);
        if (bone.length < 0) throw fail('negative bone length');
      } else if (key === 'axis') {
        open.axisValues = vector(tok, 1);
        if (tok.length >= 5) open.axisOrder = tok[4];
        open.axisLine = line;
      } else if (key === 'dof') {
        bone.dofs = tok.slice(1).map(dof);
      }
    } else if (section === ':hierarchy') {
      if (key === 'end') hierarchyDone = true;
      else if (key !== 'begin') links.push([tok, line]);
    }
  }
  if (open) throw fail("the file ends inside a bone's begin/end block");
  if (!hierarchyDone) throw fail('truncated or incomplete: no complete :hierarchy section');
  if (!skeleton.rootOrder.length) throw new Error(`${file}: :root has no 'order' line`);
  const scale = skeleton.degrees ? kDegrees : 1;
  skeleton.rootOrientation = eulerInOrder(rootAxis.order, rootAxis.values, scale, (w) => fail(w, rootAxis.line));
  const find = (name: string) => pending.findIndex((p) => p.bone.name.toLowerCase() === name.toLowerCase());
  const parent = new Array(pending.length).fill(-2);  // -2: not attached; -1: child of the root
  for (const [names, at] of links) {
    const p = names[0].toLowerCase() === 'root' ? -1 : find(names[0]);
    if (p === -1 && names[0].toLowerCase() !== 'root') throw fail(`unknown bone '${names[0]}' in :hierarchy`, at);
    for (const name of names.slice(1)) {
      const c = find(name);
      if (c < 0) throw fail(`unknown bone '${name}' in :hierarchy`, at);
      if (parent[c] !== -2) throw fail(`bone '${name}' has two parents`, at);
      parent[c] = p;
    }
  }
  // Breadth-first from the root: parents precede children; a bone left over is not attached.
  const order: number[] = [];
  for (let frontier = [-1]; frontier.length;) {
    const next = pending.map((_, b) => b).filter((b) => frontier.includes(parent[b]));
    order.push(...next);
    frontier = next;
  }
  const loose = pending.findIndex((_, b) => !order.includes(b));
  if (loose >= 0) throw fail(`bone '${pending[loose].bone.name}' is not connected to the root in :hierarchy`, pending[loose].line);
  const newIndex = new Array(pending.length);
  order.forEach((b, i) => (newIndex[b] = i));
  skeleton.bones = order.map((b) => {
    const p = pending[b];
    const axis = eulerInOrder(p.axisOrder, p.axisValues, scale, (w) => fail(w, p.axisLine));
    return { ...p.bone, parent: parent[b] < 0 ? -1 : newIndex[parent[b]], axis };
  });
  return skeleton;
}

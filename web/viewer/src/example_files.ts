// Query by example's files: a BVH alone, or an AMC with its ASF skeleton (dropped together, or the
// ASF first: the page keeps the last skeleton it read for the AMCs that follow).
import { AsfSkeleton, readAsf } from './asf_reader';
import { kAmcFps, readAmc } from './amc_reader';
import { readBvh } from './bvh_reader';
import type { ExampleMotion } from './example_motion';

export interface DroppedFile { name: string; text: () => Promise<string>; }
export type ExampleRead = { motion: ExampleMotion; name: string; source: string } | { skeleton: string };

const extension = (name: string) => name.toLowerCase().match(/\.[^.]*$/)?.[0] ?? '';

export class ExampleFiles {
  private skeleton: AsfSkeleton | null = null;

  // The motion the files give, or the skeleton read and kept; throws an Error naming the file.
  async read(files: DroppedFile[]): Promise<ExampleRead> {
    const asf = files.filter((f) => extension(f.name) === '.asf');
    const motions = files.filter((f) => ['.bvh', '.amc'].includes(extension(f.name)));
    const other = files.find((f) => !['.asf', '.bvh', '.amc'].includes(extension(f.name)));
    if (other) throw new Error(`${other.name}: not a motion file the page reads (.bvh, or .amc with its .asf)`);
    if (asf.length > 1 || motions.length > 1)
      throw new Error(`${files.map((f) => f.name).join(', ')}: drop one motion (.bvh, or .amc with its .asf) at a time`);
    if (asf.length) this.skeleton = readAsf(await asf[0].text(), asf[0].name);
    if (!motions.length) {
      if (!this.skeleton) throw new Error('no motion file dropped');
      return { skeleton: `${this.skeleton.file}: ${this.skeleton.bones.length} bones read; now drop an AMC take of it` };
    }
    const file = motions[0], text = await file.text();
    if (extension(file.name) === '.bvh') {
      return { motion: readBvh(text, file.name), name: file.name, source: '' };
    }
    if (!this.skeleton)
      throw new Error(`${file.name}: an AMC take needs its ASF skeleton: drop the .asf with it (both files at once), or the .asf first`);
    return { motion: readAmc(text, file.name, this.skeleton), name: file.name,
             source: `over ${this.skeleton.file}; AMC files carry no rate, read at CMU's ${kAmcFps}` };
  }
}

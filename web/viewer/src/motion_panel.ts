// The motion view's list: each motion's clip name and frame range (copyable) with a KNN button;
// or, after re-clustering, each cluster's exemplar motion and its members.
import { counted } from './counted';

export interface ListedMotion { clip: number; name: string; start: number; end: number;
                                frame: number; note: string; }

export const kMaxFigures = 16;  // the first motions of a list played as figures

export interface MotionPanelHooks { onKnn: (m: ListedMotion) => void; }

export function motionText(m: ListedMotion): string {
  return `${m.name} ${m.start}-${m.end - 1}`;
}

export class MotionPanel {
  motions: ListedMotion[] = [];
  constructor(private list: HTMLElement, private title: HTMLElement, private hooks: MotionPanelHooks) {}

  showMotions(title: string, motions: ListedMotion[]) {
    this.motions = motions;
    this.title.textContent = title;
    this.list.replaceChildren(...motions.map((m, i) => this.row(m, i)));
  }

  showClusters(title: string, clusters: { exemplar: ListedMotion; members: ListedMotion[] }[]) {
    this.motions = clusters.map((c) => c.exemplar);
    this.title.textContent = title;
    this.list.replaceChildren(...clusters.map((c, i) => {
      const row = this.row(c.exemplar, i);
      row.classList.add('cluster');
      const members = document.createElement('div');
      members.className = 'members';
      members.textContent = `${counted(c.members.length, 'member')}: ` + c.members.map((m) => `${m.name}:${m.frame}`).join(' ');
      row.appendChild(members);
      return row;
    }));
  }

  private row(m: ListedMotion, i: number): HTMLElement {
    const row = document.createElement('div');
    row.className = 'motion';
    row.dataset.index = String(i);
    row.dataset.clip = m.name;
    row.dataset.frame = String(m.frame);
    const text = document.createElement('span');
    text.className = 'motion-name';
    text.textContent = motionText(m);
    const note = document.createElement('span');
    note.className = 'note';
    note.textContent = m.note;
    const copy = document.createElement('button');
    copy.textContent = 'copy';
    copy.title = 'copy the clip name and frame range';
    copy.onclick = async () => {
      try { await navigator.clipboard.writeText(motionText(m)); copy.textContent = 'copied'; }
      catch { getSelection()?.selectAllChildren(text); copy.textContent = 'selected'; }
      setTimeout(() => (copy.textContent = 'copy'), 1200);
    };
    const knn = document.createElement('button');
    knn.className = 'knn';
    knn.textContent = 'KNN';
    knn.title = `nearest motions to ${m.name} frame ${m.frame}`;
    knn.onclick = () => this.hooks.onKnn(m);
    row.append(text, note, copy, knn);
    return row;
  }
}

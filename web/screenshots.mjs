// The README's screenshots (docs/viewer-*.png): the viewer on an index, a leaf and a branch
// selected, each pane saved.  node web/screenshots.mjs BUILD_DIR INDEX OUT_DIR
import { mkdirSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { browserOrSkip, launch, startDaemon, startGateway, stop } from '../tests/web/viewer_env.mjs';

const [build, index, out] = process.argv.slice(2).map((p) => p && resolve(p));
if (!out) { console.error('usage: screenshots.mjs BUILD_DIR INDEX OUT_DIR'); process.exit(2); }
const viewerDir = join(build, 'web', 'viewer');
mkdirSync(out, { recursive: true });
const { chromium, puppeteer } = browserOrSkip(viewerDir);
const daemon = await startDaemon(join(build, 'daemon', 'posetreed'), index);
const gateway = await startGateway(join(build, 'web', 'posetree-web'), daemon.endpoint, join(viewerDir, 'dist'));
const browser = await launch(puppeteer, chromium, 1400, 900);
try {
  const page = await browser.newPage();
  await page.goto(gateway.url);
  await page.waitForFunction(() => window.posetreeViewer?.firstTreeMs > 0, { timeout: 120000 });
  const idle = () => page.waitForFunction(() => window.posetreeViewer.busy === 0, { timeout: 60000 });
  await idle();
  const node = await page.evaluate(async () => {
    const v = window.posetreeViewer, t = v.tree(), size = new Int32Array(t.nodeCount);
    for (let l = 0; l < t.leafCount; ++l) for (let n = l; n >= 0; n = t.parent[n]) size[n] += 1;
    const order = [...Array(t.nodeCount).keys()].filter((n) => n >= t.leafCount && t.parent[n] >= 0 && size[n] >= 16)
      .sort((a, b) => size[a] - size[b]);
    for (const n of order) if ((await v.api.region([n], t.ref)).value.segments.length >= 9) return n;
    return -1;
  });
  // A leaf of that branch for the center view, then the branch for the motion view.
  const leaf = await page.evaluate((n) => { const t = window.posetreeViewer.tree(); for (let l = 0; l < t.leafCount; ++l) { let m = l; while (m >= 0 && m !== n) m = t.parent[m]; if (m === n) return l; } return 0; }, node);
  const [x, y] = await page.evaluate((l) => window.posetreeViewer.treeView.leafPage(l), leaf);
  await page.mouse.click(x, y);
  await idle();
  await page.evaluate((n) => { const v = window.posetreeViewer; v.treeView.markSubtree(n); v.treeView.hooks.onBranch(n); }, node);
  await page.waitForFunction(() => window.posetreeViewer.player?.figureCount() > 0, { timeout: 60000 });
  await idle();
  await new Promise((r) => setTimeout(r, 1500));  // the figures mid-motion
  await page.mouse.move(5, 5);
  for (const [pane, name] of [['#tree-pane', 'tree'], ['#center-pane', 'center'], ['#motion-pane', 'motion']])
    await (await page.$(pane)).screenshot({ path: join(out, `viewer-${name}.png`) });
  // And the tree zoomed in about the selected leaf, as the wheel zooms it.
  for (let i = 0; i < 4; ++i) { await page.mouse.move(x, y); await page.mouse.wheel({ deltaY: -250 }); await new Promise((r) => setTimeout(r, 150)); }
  await page.mouse.move(x, y);
  await new Promise((r) => setTimeout(r, 300));
  await (await page.$('#tree-pane')).screenshot({ path: join(out, 'viewer-tree-zoom.png') });
  console.log(`screenshots in ${out}: leaf ${leaf}, branch ${node}`);
} finally {
  await browser.close();
  await stop(gateway);
  await stop(daemon);
}

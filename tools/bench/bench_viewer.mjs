// The viewer's figures in headless Chromium (software WebGL, SwiftShader, without a GPU): time
// from opening the page to a drawn tree view, and frame times from Chromium's performance timeline
// while panning the tree and while playing 16 motions at once.
//   node tools/bench/bench_viewer.mjs BUILD_DIR INDEX [--runs 3] [--seconds 4] [--json]
import { join } from 'node:path';
import { browserOrSkip, launch, startDaemon, startGateway, stop } from '../../tests/web/viewer_env.mjs';

const args = process.argv.slice(2);
const opt = (name, def) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : def; };
const [build, index] = args;
if (!build || !index) { console.error('usage: bench_viewer.mjs BUILD_DIR INDEX [--runs 3] [--seconds 4] [--json]'); process.exit(2); }
const runs = Number(opt('--runs', 3)), seconds = Number(opt('--seconds', 4));
const viewerDir = join(build, 'web', 'viewer');
const { chromium, puppeteer } = browserOrSkip(viewerDir);
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; };
const pct = (xs, p) => { const s = [...xs].sort((a, b) => a - b); return s[Math.min(s.length - 1, Math.floor(p * s.length))]; };

// Frame intervals (ms) from the trace's DrawFrame events of the page's compositor.
function frameIntervals(trace) {
  const events = JSON.parse(trace).traceEvents.filter((e) => e.name === 'DrawFrame' && e.ph !== 'E');
  const times = events.map((e) => e.ts / 1000).sort((a, b) => a - b);
  return times.slice(1).map((t, i) => t - times[i]);
}

function summary(intervals) {
  const mean = intervals.reduce((a, b) => a + b, 0) / Math.max(intervals.length, 1);
  return { frames: intervals.length + 1, mean_ms: +mean.toFixed(2), p50_ms: +median(intervals).toFixed(2),
           p95_ms: +pct(intervals, 0.95).toFixed(2), fps: +(1000 / mean).toFixed(1) };
}

const daemon = await startDaemon(join(build, 'daemon', 'posetreed'), index);
const gateway = await startGateway(join(build, 'web', 'posetree-web'), daemon.endpoint, join(viewerDir, 'dist'));
const browser = await launch(puppeteer, chromium, 1400, 900);
const result = { index, chromium: (await browser.version()), renderer: '', first_view_ms: [], leaves: 0 };
try {
  for (let r = 0; r < runs; ++r) {
    const page = await browser.newPage();
    await page.goto(gateway.url);
    await page.waitForFunction(() => window.posetreeViewer?.firstTreeMs > 0, { timeout: 120000 });
    result.first_view_ms.push(+(await page.evaluate(() => window.posetreeViewer.firstTreeMs)).toFixed(1));
    if (r < runs - 1) await page.close();
    else {
      result.leaves = await page.evaluate(() => window.posetreeViewer.tree().leafCount);
      result.renderer = await page.evaluate(() => {
        const gl = window.posetreeViewer.treeView.canvas.renderer.getContext();
        const ext = gl.getExtension('WEBGL_debug_renderer_info');
        return ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
      });
      await page.waitForFunction(() => window.posetreeViewer.busy === 0);
      // Panning: the mouse drags across the tree for `seconds` while the timeline records.
      const box = await page.$eval('#tree', (e) => { const r = e.getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; });
      const cx = box[0] + box[2] / 2, cy = box[1] + box[3] / 2;
      await page.mouse.move(cx, cy);
      await page.mouse.down();
      await page.tracing.start({ categories: ['devtools.timeline', 'disabled-by-default-devtools.timeline.frame'] });
      const t0 = Date.now();
      for (let i = 0; Date.now() - t0 < seconds * 1000; ++i) {
        await page.mouse.move(cx + 200 * Math.sin(i / 15), cy + 120 * Math.cos(i / 20));
        await new Promise((res) => setTimeout(res, 8));
      }
      result.pan = summary(frameIntervals((await page.tracing.stop()).toString()));
      await page.mouse.up();
      // Sixteen motions: the branch with the most segments below a third of the leaves, played.
      const node = await page.evaluate(() => {
        const t = window.posetreeViewer.tree(), size = new Int32Array(t.nodeCount);
        for (let l = 0; l < t.leafCount; ++l) for (let n = l; n >= 0; n = t.parent[n]) size[n] += 1;
        let best = -1;
        for (let n = t.leafCount; n < t.nodeCount; ++n)
          if (t.parent[n] >= 0 && size[n] >= 40 && (best < 0 || size[n] < size[best])) best = n;
        return best;
      });
      // Selected as a click on its edge does (a click's target could be a glyph among 5,000).
      await page.evaluate((n) => { const v = window.posetreeViewer; v.treeView.markSubtree(n); v.treeView.hooks.onBranch(n); }, node);
      await page.waitForFunction(() => window.posetreeViewer.player?.figureCount() === 16, { timeout: 60000 });
      await page.waitForFunction(() => window.posetreeViewer.busy === 0);
      await page.tracing.start({ categories: ['devtools.timeline', 'disabled-by-default-devtools.timeline.frame'] });
      const drawn0 = await page.evaluate(() => window.posetreeViewer.player.framesDrawn);
      await new Promise((res) => setTimeout(res, seconds * 1000));
      const drawn1 = await page.evaluate(() => window.posetreeViewer.player.framesDrawn);
      result.play16 = summary(frameIntervals((await page.tracing.stop()).toString()));
      result.play16.player_frames_per_s = +((drawn1 - drawn0) / seconds).toFixed(1);
      await page.screenshot({ path: join(build, 'web-bench-play16.png') });
    }
  }
  result.first_view_median_ms = median(result.first_view_ms);
} finally {
  await browser.close();
  await stop(gateway);
  await stop(daemon);
}
if (args.includes('--json')) console.log(JSON.stringify(result, null, 1));
else {
  console.log(`${result.index}: ${result.leaves} leaves; ${result.chromium}, WebGL renderer ${result.renderer}`);
  console.log(`  first drawn tree view: median ${result.first_view_median_ms} ms of ${result.first_view_ms.join(', ')}`);
  for (const k of ['pan', 'play16'])
    console.log(`  ${k}: ${result[k].frames} frames, mean ${result[k].mean_ms} ms (${result[k].fps} fps), p50 ${result[k].p50_ms}, p95 ${result[k].p95_ms}`);
}

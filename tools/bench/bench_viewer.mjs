// The viewer's figures in headless Chromium (without a GPU: software WebGL, SwiftShader, for the
// motion view; the tree view is Canvas 2-D): time from opening the page to a drawn tree view, and
// frame times from Chromium's performance timeline while panning the tree and while playing 16
// motions at once.
//   node tools/bench/bench_viewer.mjs BUILD_DIR INDEX [--runs 3] [--seconds 4] [--baseline DIST] [--json]
// --baseline: another build's viewer files (its dist/), whose first view is measured too, each run
// of it right after one of this build's, on the same daemon and browser: a before/after pair.
import { join, resolve } from 'node:path';
import { browserOrSkip, launch, startDaemon, startGateway, stop } from '../../tests/web/viewer_env.mjs';

const args = process.argv.slice(2);
const opt = (name, def) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : def; };
const [build, index] = args.slice(0, 2).map((p) => p && resolve(p));
if (!build || !index) { console.error('usage: bench_viewer.mjs BUILD_DIR INDEX [--runs 3] [--seconds 4] [--baseline DIST] [--json]'); process.exit(2); }
const baselineDist = opt('--baseline', '') && resolve(opt('--baseline', ''));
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
const baseline = baselineDist && await startGateway(join(build, 'web', 'posetree-web'), daemon.endpoint, baselineDist);
const browser = await launch(puppeteer, chromium, 1400, 900);
const result = { index, chromium: (await browser.version()), renderer: '', first_view_ms: [], leaves: 0 };
// One fresh page to its first drawn tree view: the time, and where it went (the page's own loading
// until DOMContentLoaded; the script's marks: its start, the views made, Info's reply; then the
// Tree and Poses round trips and the first draw).
// Each in a browser context of its own, as a new visitor's (no cache, and a renderer process of
// its own: in a shared one the page before's teardown held the next page's parser for ~1 s).
async function firstView(url) {
  const page = await (await browser.createBrowserContext()).newPage();
  await page.goto(url);
  try {
    await page.waitForFunction(() => window.posetreeViewer?.firstTreeMs > 0, { timeout: 300000 });
  } catch (e) {
    throw new Error(`${url}: no tree view within 300 s (${e.message}); the page says: ${await page.$eval('#errors', (x) => x.textContent).catch(() => '?')}`);
  }
  const ms = +(await page.evaluate(() => window.posetreeViewer.firstTreeMs)).toFixed(1);
  const parts = await page.evaluate(() => ({
    loaded_ms: +performance.getEntriesByType('navigation')[0].domContentLoadedEventEnd.toFixed(1),
    // Where a slow page's load went: the document's request and response, the script's fetch.
    ...Object.fromEntries(['requestStart', 'responseStart', 'responseEnd', 'domInteractive']
      .map((k) => [`html_${k}_ms`, +performance.getEntriesByType('navigation')[0][k].toFixed(1)])),
    ...Object.fromEntries(performance.getEntriesByType('resource').filter((e) => /viewer\.(js|css)$/.test(e.name))
      .flatMap((e) => [[`${e.name.split('/').pop()}_start_ms`, +e.startTime.toFixed(1)], [`${e.name.split('/').pop()}_end_ms`, +e.responseEnd.toFixed(1)]])),
    ...Object.fromEntries(performance.getEntriesByType('mark').map((m) => [`${m.name}_at_ms`, +m.startTime.toFixed(1)])),
    ...Object.fromEntries(Object.entries(window.posetreeViewer.treeTimes).map(([k, v]) => [k, +v.toFixed(1)])) }));
  return { page, ms, parts };
}
if (baseline) Object.assign(result, { baseline: baselineDist, baseline_first_view_ms: [] });
try {
  // The floor of this machine and browser: a bare page that changes one thing every animation
  // frame, measured the same way: a WebGL canvas of the page's size cleared (the motion view's
  // kind of frame), and a 2-D bitmap twice the tree pane's size moved by a CSS transform beside a
  // still pane (a pan frame of the tree view, without the viewer's own work).
  for (const kind of ['webgl2', 'css']) {
    const page = await browser.newPage();
    // The CSS page: the bitmap in a pane where the tree's is, beside a still pane filling the rest.
    await page.setContent(kind === 'css' ? '<body style="margin:0;display:flex;background:#eeebe4"><div style="position:relative;width:770px;height:900px;overflow:hidden">' +
                                           '<canvas id=c></canvas></div><div style="flex:1;font:13px sans-serif">' + 'a still pane '.repeat(600) + '</div></body>'
                                         : '<canvas id=c width=1400 height=900></canvas>');
    await page.tracing.start({ categories: ['devtools.timeline', 'disabled-by-default-devtools.timeline.frame'] });
    await page.evaluate((s, kind) => new Promise((done) => {
      const c = document.getElementById('c'), t0 = performance.now();
      const gl = kind === 'webgl2' ? c.getContext('webgl2') : null;
      if (!gl) {
        c.width = 1540; c.height = 1800;
        c.style.cssText = 'position:absolute;left:-385px;top:-450px;will-change:transform';
        const g = c.getContext('2d', { alpha: false, willReadFrequently: true });
        g.fillStyle = '#fbfaf7'; g.fillRect(0, 0, c.width, c.height);
      }
      const step = (now) => {
        const t = (now - t0) / 1000;
        if (gl) { gl.clearColor((now % 1000) / 1000, 0.5, 0.5, 1); gl.clear(gl.COLOR_BUFFER_BIT); }
        else c.style.transform = `translate(${Math.round(100 * Math.cos(t * 2))}px, ${Math.round(80 * Math.sin(t * 3))}px)`;
        if (now - t0 < s * 1000) requestAnimationFrame(step); else done();
      };
      requestAnimationFrame(step);
    }), seconds, kind);
    result[kind === 'css' ? 'bare_css_bitmap' : 'bare_canvas'] = summary(frameIntervals(Buffer.from(await page.tracing.stop()).toString('utf8')));
    await page.close();
  }
  for (let r = 0; r < runs; ++r) {
    if (baseline) {
      const before = await firstView(baseline.url);
      result.baseline_first_view_ms.push(before.ms);
      result.baseline_first_view_parts = before.parts;
      await before.page.browserContext().close();
    }
    const { page, ms, parts } = await firstView(gateway.url);
    result.first_view_ms.push(ms);
    result.first_view_parts = parts;
    (result.first_view_parts_each ??= []).push(parts);
    if (r < runs - 1) await page.browserContext().close();
    else {
      result.leaves = await page.evaluate(() => window.posetreeViewer.tree().leafCount);
      // Once the tree's bitmap has its margins too (drawn when the page is first idle after the
      // first view): a drag that starts before pays for that one draw.
      await page.waitForFunction(() => window.posetreeViewer.busy === 0 && !window.posetreeViewer.treeView.canvas.partial);
      // Panning: every animation frame moves the view as a drag does (the drag handler's own
      // panPixels), for `seconds`, while the timeline records. Driven inside the page: input sent
      // over the DevTools protocol arrives too slowly here to ask for a frame every 16 ms.
      await page.tracing.start({ categories: ['devtools.timeline', 'disabled-by-default-devtools.timeline.frame'] });
      const layers = await page.evaluate((s) => new Promise((done) => {
        const c = window.posetreeViewer.treeView.canvas, t0 = performance.now(), l0 = c.layerDraws;
        const step = (now) => {
          const t = (now - t0) / 1000;
          c.panPixels(6 * Math.cos(t * 2), 4 * Math.sin(t * 3));
          if (now - t0 < s * 1000) requestAnimationFrame(step); else done(c.layerDraws - l0);
        };
        requestAnimationFrame(step);
      }), seconds);
      result.pan = summary(frameIntervals(Buffer.from(await page.tracing.stop()).toString('utf8')));
      result.pan.layer_redraws = layers;
      // Sixteen motions: the smallest branch whose region has at least 16 segments, played.
      const node = await page.evaluate(async () => {
        const v = window.posetreeViewer, t = v.tree(), size = new Int32Array(t.nodeCount);
        for (let l = 0; l < t.leafCount; ++l) for (let n = l; n >= 0; n = t.parent[n]) size[n] += 1;
        const order = [...Array(t.nodeCount).keys()].filter((n) => n >= t.leafCount && t.parent[n] >= 0 && size[n] >= 16)
          .sort((a, b) => size[a] - size[b]);
        for (const n of order) if ((await v.api.region([n], t.ref)).value.segments.length >= 16) return n;
        return -1;
      });
      if (node < 0) throw new Error('no branch with 16 segments');
      // Selected as a click on its edge does (a click's target could be a glyph among 5,000).
      await page.evaluate((n) => { const v = window.posetreeViewer; v.treeView.markSubtree(n); v.treeView.hooks.onBranch(n); }, node);
      await page.waitForFunction(() => window.posetreeViewer.player?.figureCount() === 16, { timeout: 60000 });
      await page.waitForFunction(() => window.posetreeViewer.busy === 0);
      await page.tracing.start({ categories: ['devtools.timeline', 'disabled-by-default-devtools.timeline.frame'] });
      const drawn0 = await page.evaluate(() => window.posetreeViewer.player.framesDrawn);
      await new Promise((res) => setTimeout(res, seconds * 1000));
      const drawn1 = await page.evaluate(() => window.posetreeViewer.player.framesDrawn);
      result.play16 = summary(frameIntervals(Buffer.from(await page.tracing.stop()).toString("utf8")));
      result.renderer = await page.evaluate(() => {
        const gl = window.posetreeViewer.player.renderer.getContext();
        const ext = gl.getExtension('WEBGL_debug_renderer_info');
        return ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
      });
      result.play16.player_frames_per_s = +((drawn1 - drawn0) / seconds).toFixed(1);
      await page.screenshot({ path: join(build, 'web-bench-play16.png') });
    }
  }
  result.first_view_median_ms = median(result.first_view_ms);
  if (baseline) result.baseline_first_view_median_ms = median(result.baseline_first_view_ms);
} finally {
  await browser.close();
  await stop(gateway);
  if (baseline) await stop(baseline);
  await stop(daemon);
}
if (args.includes('--json')) console.log(JSON.stringify(result, null, 1));
else {
  console.log(`${result.index}: ${result.leaves} leaves; ${result.chromium}, the motion view's WebGL renderer ${result.renderer}`);
  console.log(`  first drawn tree view: median ${result.first_view_median_ms} ms of ${result.first_view_ms.join(', ')}; last: ${JSON.stringify(result.first_view_parts)}`);
  if (baseline) console.log(`  baseline ${baselineDist}: median ${result.baseline_first_view_median_ms} ms of ${result.baseline_first_view_ms.join(', ')}; last: ${JSON.stringify(result.baseline_first_view_parts)}`);
  for (const k of ['bare_canvas', 'bare_css_bitmap', 'pan', 'play16'])
    console.log(`  ${k}: ${result[k].frames} frames, mean ${result[k].mean_ms} ms (${result[k].fps} fps), p50 ${result[k].p50_ms}, p95 ${result[k].p95_ms}${k === "pan" ? `, layer redrawn ${result.pan.layer_redraws} times` : ""}`);
}

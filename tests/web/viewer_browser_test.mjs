// The viewer in a real browser against posetreed on the tiny index: the tree view draws one glyph
// per leaf, a leaf click gives CenterView's rings, a branch lists exactly Region's segments, KNN
// from a motion lists the CLI's answer in order, the preference slider re-clusters as the CLI
// does, and daemon errors, gateway refusals and a daemon that is down (mid-session or when the page
// opens) show as text.
import assert from 'node:assert/strict';
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { browserOrSkip, cli, launch, need, startDaemon, startGateway, stop } from './viewer_env.mjs';

const env = need(['POSETREED', 'POSETREE_CLI', 'POSETREE_WEB', 'POSETREE_VIEWER_DIR', 'POSETREE_TEST_INDEX',
                               'POSETREE_LEVELS_INDEX', 'POSETREE_ARTIFACTS', 'POSETREE_SOURCE_DIR']);
const { chromium, puppeteer } = browserOrSkip(env.POSETREE_VIEWER_DIR);
const dist = join(env.POSETREE_VIEWER_DIR, 'dist');
mkdirSync(env.POSETREE_ARTIFACTS, { recursive: true });
const shot = (page, name) => page.screenshot({ path: join(env.POSETREE_ARTIFACTS, `${name}.png`) });

const daemon = await startDaemon(env.POSETREED, env.POSETREE_TEST_INDEX);
const gateway = await startGateway(env.POSETREE_WEB, daemon.endpoint, dist, ['--timeout-ms', '2000']);
const browser = await launch(puppeteer, chromium);
const ask = (args) => cli(env.POSETREE_CLI, daemon.endpoint, args);
let failed = false;
try {
  const page = await browser.newPage();
  const consoleErrors = [];
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.goto(gateway.url);
  await page.waitForFunction(() => window.posetreeViewer?.firstTreeMs > 0, { timeout: 60000 });
  const idle = () => page.waitForFunction(() => window.posetreeViewer.busy === 0, { timeout: 60000 });
  await idle();
  await shot(page, 'tree-view');

  // 1. One glyph per leaf: a glyph where it has room at this zoom (the larger cluster first), a
  //    dot where it has none yet, the drawn glyphs never overlapping; ink at every leaf's place on
  //    screen; zooming in makes room for more glyphs, and from a zoom of 256 on every leaf has its own.
  const tree = ask(['tree']);
  const drawn = () => page.evaluate(() => {
    const t = window.posetreeViewer.treeView;
    return { glyphs: t.glyphCount(), dots: t.dotCount(), attribute: Number(t.canvas.element.dataset.glyphs) };
  });
  const atStart = await drawn();
  assert.equal(atStart.glyphs + atStart.dots, tree.leaves, 'a glyph or a dot per leaf of the tree');
  assert.equal(atStart.attribute, atStart.glyphs, 'data-glyphs counts the glyphs drawn');
  assert.ok(atStart.glyphs >= 20 && atStart.dots > 0, `glyphs where there is room: ${JSON.stringify(atStart)}`);
  const overlaps = await page.evaluate(() => {
    const boxes = window.posetreeViewer.treeView.glyphBoxes();
    let n = 0;
    for (let i = 0; i < boxes.length; ++i) for (let j = i + 1; j < boxes.length; ++j) {
      const [a, b] = [boxes[i], boxes[j]];
      if (a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]) ++n;
    }
    return n;
  });
  assert.equal(overlaps, 0, 'no two drawn glyphs overlap');
  const inked = await page.evaluate(() => {
    const v = window.posetreeViewer, c = v.treeView.canvas.domElement;
    const img = c.getContext('2d').getImageData(0, 0, c.width, c.height).data, rect = c.getBoundingClientRect();
    const scale = c.width / rect.width;
    let inked = 0;
    for (let l = 0; l < v.tree().leafCount; ++l) {
      const [px, py] = v.treeView.leafPage(l);
      const cx = Math.round((px - rect.left) * scale), cy = Math.round((py - rect.top) * scale);
      let found = false;
      for (let dy = -4; dy <= 4 && !found; ++dy) for (let dx = -4; dx <= 4 && !found; ++dx) {
        const i = ((cy + dy) * c.width + (cx + dx)) * 4;
        // A bone's colour (blue or red side) or a dot's grey differs from the background's near-white.
        if (img[i] + img[i + 1] + img[i + 2] < 600) found = true;
      }
      if (found) ++inked;
    }
    return inked;
  });
  assert.equal(inked, tree.leaves, 'every leaf has a glyph or a dot drawn at its place');
  const zoomTo = (factor) => page.evaluate((f) => {
    window.posetreeViewer.treeView.canvas.setZoom(f);
    return new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
  }, factor);
  await zoomTo(8);
  const zoomed = await drawn();
  assert.equal(zoomed.glyphs + zoomed.dots, tree.leaves);
  assert.ok(zoomed.glyphs > atStart.glyphs, `zooming in shows more glyphs (${zoomed.glyphs} > ${atStart.glyphs})`);
  await shot(page, 'tree-view-zoom-8');
  await zoomTo(4096);
  assert.deepEqual(await drawn(), { glyphs: tree.leaves, dots: 0, attribute: tree.leaves }, 'one glyph per leaf, zoomed in');
  await zoomTo(1);
  assert.deepEqual(await drawn(), atStart, 'back at zoom 1, the same glyphs');
  // A drag moves the bitmap drawn around the view by the drag (a CSS transform): its pixels
  // unchanged, the strokes not drawn again, and the leaves' places moved with it.
  await page.waitForFunction(() => !window.posetreeViewer.treeView.canvas.partial);  // its margins drawn too
  const panned = await page.evaluate(() => {
    const v = window.posetreeViewer, c = v.treeView.canvas, e = c.domElement, g = e.getContext('2d');
    const pixels = () => g.getImageData(0, 0, e.width, e.height).data;
    const before = pixels(), rect0 = e.getBoundingClientRect(), leaf0 = v.treeView.leafPage(0), draws = c.layerDraws;
    c.panPixels(20, 10);
    return new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(() => {
      const after = pixels(), rect1 = e.getBoundingClientRect(), leaf1 = v.treeView.leafPage(0);
      let changed = 0;
      for (let i = 0; i < after.length; ++i) changed += after[i] !== before[i];
      r({ changed, redrawn: c.layerDraws - draws, moved: [rect1.left - rect0.left, rect1.top - rect0.top],
          leafMoved: [leaf1[0] - leaf0[0], leaf1[1] - leaf0[1]].map((d) => +d.toFixed(3)) });
    })));
  });
  assert.deepEqual(panned, { changed: 0, redrawn: 0, moved: [20, 10], leafMoved: [20, 10] }, 'a drag moves the drawn tree');
  await page.evaluate(() => window.posetreeViewer.treeView.canvas.panPixels(-20, -10));
  // The wheel scales that bitmap while it turns, then draws at full detail: zoom 8's glyphs.
  const box = await (await page.$('#tree')).boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.wheel({ deltaY: -Math.log(8) / 0.0015 });
  await page.waitForFunction((n) => window.posetreeViewer.treeView.glyphCount() === n, { timeout: 10000 }, zoomed.glyphs);
  await page.mouse.wheel({ deltaY: Math.log(8) / 0.0015 });
  await page.waitForFunction((n) => window.posetreeViewer.treeView.glyphCount() === n, { timeout: 10000 }, atStart.glyphs);
  await zoomTo(1);
  // The tree view needs no three.js: its chunk is fetched only after the first view was drawn.
  const threeFetched = () => page.evaluate(() => performance.getEntriesByType('resource')
    .filter((e) => /motion_player-\w+\.js$/.test(e.name)).map((e) => e.startTime - performance.getEntriesByName('first-view')[0].startTime));
  await page.waitForFunction(() => performance.getEntriesByType('resource').some((e) => /motion_player-\w+\.js$/.test(e.name)));
  const after = await threeFetched();
  assert.ok(after.length === 1 && after[0] > 0, `three.js's chunk fetched after the first view (ms after it: ${after})`);

  // Hover names the exemplar.
  const leaf = await page.evaluate(() => { const t = window.posetreeViewer.treeView; let l = 7; while (!t.hasGlyph(l)) ++l; return l; });
  const [lx, ly] = await page.evaluate((l) => window.posetreeViewer.treeView.leafPage(l), leaf);
  await page.mouse.move(lx, ly);
  const tip = await page.$eval('#tooltip', (e) => e.textContent);
  const ex = tree.leaf_exemplars[leaf];
  const frames = tree.leaf_frames[leaf];
  assert.ok(tip.includes(`${ex.clip} frame ${ex.frame}`) && tip.includes(`cluster of ${frames} frame${frames === 1 ? '' : 's'}`), `tooltip: ${tip}`);

  // 2. A leaf click: the center view's rings equal CenterView's answer; clicking a pose re-centres.
  await page.mouse.click(lx, ly);
  await page.waitForFunction((l) => window.posetreeViewer.centerView?.centre === l, {}, leaf);
  await idle();
  const rings = (answer) => Object.fromEntries(answer.ring_sizes.map((n, d) => [d, n]).filter(([d, n]) => d > 0 && n > 0));
  const first = ask(['center', String(leaf)]);
  assert.deepEqual(await page.evaluate(() => window.posetreeViewer.centerView.ringCounts()), rings(first));
  await shot(page, 'center-view');
  // A pose on the innermost ring (the view shows the nearest rings; the rest need zooming out).
  const nearest = Math.min(...first.edge_counts.filter((d) => d > 0));
  const other = first.edge_counts.findIndex((d) => d === nearest);
  const [ox, oy] = await page.evaluate((l) => window.posetreeViewer.centerView.leafPage(l), other);
  await page.mouse.click(ox, oy);
  await page.waitForFunction((l) => window.posetreeViewer.centerView?.centre === l, {}, other);
  await idle();
  assert.deepEqual(await page.evaluate(() => window.posetreeViewer.centerView.ringCounts()), rings(ask(['center', String(other)])));

  // 3. A branch click lists exactly Region's segments: the largest branch of at most 300 segments
  //    whose edge middle a click reaches.
  const branch = await page.evaluate(() => {
    const v = window.posetreeViewer, t = v.tree(), size = new Int32Array(t.nodeCount);
    for (let l = 0; l < t.leafCount; ++l) for (let n = l; n >= 0; n = t.parent[n]) size[n] += 1;
    const order = [...Array(t.nodeCount).keys()].filter((n) => n >= t.leafCount && t.parent[n] >= 0 && size[n] <= t.leafCount / 3)
      .sort((a, b) => size[b] - size[a]);
    for (const n of order) { const [x, y] = v.treeView.branchPage(n); const hit = v.treeView.hitTest(x, y); if (hit && hit.branch === n) return n; }
    return -1;
  });
  assert.ok(branch >= 0, 'a clickable branch');
  const [bx, by] = await page.evaluate((n) => window.posetreeViewer.treeView.branchPage(n), branch);
  const treeDraws = () => page.evaluate(() => { const c = window.posetreeViewer.treeView.canvas; return { full: c.layerDraws, box: c.boxDraws }; });
  const drawsBefore = await treeDraws();
  await page.mouse.click(bx, by);
  await page.waitForFunction((n) => window.posetreeViewer.selection()?.nodes[0] === n, {}, branch);
  await idle();
  // The bitmap is drawn again on the next animation frame, which a loaded machine may hold back
  // past the Region's answer: wait for a draw of either kind, then check which it was.
  await page.waitForFunction((before) => {
    const c = window.posetreeViewer.treeView.canvas;
    return c.boxDraws > before.box || c.layerDraws > before.full;
  }, { timeout: 60000 }, drawsBefore);
  // Selecting it drew only the old and the new selection's corners of the tree's bitmap again,
  // in the selection's colour, and as a full redraw of the bitmap draws them.
  const drawsAfter = await treeDraws();
  assert.equal(drawsAfter.full, drawsBefore.full, 'a selection does not draw the whole tree again');
  assert.ok(drawsAfter.box > drawsBefore.box, 'it draws the selection\'s box');
  const redrawn = await page.evaluate(() => {
    const c = window.posetreeViewer.treeView.canvas, e = c.domElement, g = e.getContext('2d');
    const boxed = g.getImageData(0, 0, e.width, e.height).data;
    let orange = 0;
    for (let i = 0; i < boxed.length; i += 4) orange += Math.abs(boxed[i] - 242) + Math.abs(boxed[i + 1] - 140) + Math.abs(boxed[i + 2] - 13) < 60;
    c.invalidate();
    return new Promise((r) => {
      const wait = () => {
        if (c.partial || c.layerDraws === 0) { requestAnimationFrame(wait); return; }
        const full = g.getImageData(0, 0, e.width, e.height).data;
        let differ = 0;
        for (let i = 0; i < full.length; i += 4)
          differ += Math.abs(full[i] - boxed[i]) + Math.abs(full[i + 1] - boxed[i + 1]) + Math.abs(full[i + 2] - boxed[i + 2]) > 24;
        r({ orange, differ, pixels: full.length / 4 });
      };
      requestAnimationFrame(() => requestAnimationFrame(wait));
    });
  });
  assert.ok(redrawn.orange > 20, `the selected branch is drawn in its colour (${redrawn.orange} pixels)`);
  // (Antialiasing differs in a few pixels, 22 here: a smaller path may be rasterized another way.)
  assert.ok(redrawn.differ <= 100, `the boxed redraw matches a full one (${redrawn.differ} of ${redrawn.pixels} pixels differ)`);
  const region = ask(['region', String(branch)]);
  const listed = () => page.$$eval('#motions .motion', (rows) => rows.map((r) => ({
    clip: r.dataset.clip, frame: Number(r.dataset.frame), text: r.querySelector('.motion-name').textContent,
    note: r.querySelector('.note').textContent })));
  const rows = await listed();
  assert.deepEqual(rows.map((r) => r.text), region.segments.map((s) => `${s.clip} ${s.start}-${s.end - 1}`));
  assert.deepEqual(rows.map((r) => r.frame), region.segments.map((s) => s.centre));
  assert.ok(region.segments.length > 1, 'the branch has several segments');
  await page.waitForFunction(() => window.posetreeViewer.player?.figureCount() > 0);
  await shot(page, 'motion-view-region');

  // 4. KNN from a motion (k 5, min_gap 20) lists the CLI's answer in order.
  const setInput = (sel, value) => page.$eval(sel, (e, v) => { e.value = v; e.dispatchEvent(new Event('input')); }, String(value));
  await setInput('#knn-k', 5);
  await setInput('#knn-gap', 20);
  const from = rows[1];
  await page.click('#motions .motion[data-index="1"] button.knn');
  await page.waitForFunction((t) => document.querySelector('#motions-title').textContent.includes(t), {}, `nearest to ${from.clip} frame ${from.frame}`);
  await idle();
  const knn = ask(['knn', '--clip', from.clip, '--frame', String(from.frame), '-k', '5', '--min-gap', '20']);
  const knnRows = await listed();
  assert.deepEqual(knnRows.map((r) => [r.clip, r.frame, r.note]),
                   knn.matches.map((m) => [m.clip, m.frame, `d ${m.distance.toFixed(4)}`]));
  assert.equal(knnRows.length, 5);
  await shot(page, 'motion-view-knn');

  // Query by example: a BVH file read in the browser, its window sent raw (WindowQuery). The CLI
  // imports the file with posetree's importer instead, so the nearest match must agree (clip, and
  // frame within 3), not every distance's last digit.
  const bvh = join(env.POSETREE_SOURCE_DIR, 'data', 'cmu', 'bvh-daz', '07_01.bvh');
  await setInput('#knn-k', 3);
  await setInput('#knn-gap', -1);
  const choose = async (...files) => (await page.$('#example-file')).uploadFile(...files);
  // Finds the nearest motions to `frame` of the chosen file; its rows, and the CLI's answer.
  const queryByExample = async (file, frame) => {
    await page.waitForSelector('#example:not([hidden])');
    await setInput('#example-frame', frame);
    await page.click('#example-find');
    await page.waitForFunction((t) => document.querySelector('#motions-title').textContent.includes(t), { timeout: 30000 }, `nearest to the dropped file's frame ${frame}`);
    await idle();
    return { rows: await listed(), cli: ask(['knn', '--file', file, '--frame', String(frame), '-k', '3']) };
  };
  await choose(bvh);
  const byBvh = await queryByExample(bvh, 40);
  assert.equal(byBvh.rows.length, 3);
  assert.equal(byBvh.rows[0].clip, byBvh.cli.matches[0].clip, 'query by example: the nearest clip');
  assert.ok(Math.abs(byBvh.rows[0].frame - byBvh.cli.matches[0].frame) <= 3, `query by example: frame ${byBvh.rows[0].frame} vs the CLI's ${byBvh.cli.matches[0].frame}`);
  await shot(page, 'query-by-example');

  // Query by example with AMC: the browser reads the ASF and the AMC by the importer's forward
  // kinematics. An AMC alone is refused; its ASF chosen first is kept for it (the CLI finds the
  // ASF beside the AMC); the nearest match agrees with `posetree knn --file X.amc` and is the take
  // itself (01_02 is in the index).
  const errorText = () => page.$eval('#errors', (e) => e.textContent);
  const expectError = async (needle) => {
    await page.waitForFunction((t) => document.querySelector('#errors').textContent.includes(t), { timeout: 20000 }, needle);
  };
  const amcDir = join(env.POSETREE_SOURCE_DIR, 'data', 'cmu', 'asf-amc', '01');
  const amc = join(amcDir, '01_02.amc'), asf = join(amcDir, '01.asf');
  await choose(amc);
  await expectError('01_02.amc: an AMC take needs its ASF skeleton');
  assert.ok(await page.$eval('#example', (e) => e.hidden), 'no query without the skeleton');
  await choose(asf);
  await page.waitForFunction(() => document.querySelector('#drop-note').textContent.includes('01.asf: 30 bones read'));
  await choose(amc);
  await page.waitForSelector('#example:not([hidden])');
  assert.match(await page.$eval('#example-name', (e) => e.textContent), /^01_02\.amc: \d+ frames at 30 fps \(\d+ at 120\.0 in the file; over 01\.asf/);
  const byAmc = await queryByExample(amc, 300);
  assert.equal(byAmc.rows[0].clip, byAmc.cli.matches[0].clip, 'AMC query by example: the nearest clip');
  assert.equal(byAmc.rows[0].clip, '01_02', 'AMC query by example: its own take first');
  assert.ok(Math.abs(byAmc.rows[0].frame - byAmc.cli.matches[0].frame) <= 3, `AMC query by example: frame ${byAmc.rows[0].frame} vs the CLI's ${byAmc.cli.matches[0].frame}`);
  await shot(page, 'query-by-example-amc');
  // Broken files name the file and the line; a skeleton without a joint the model needs, the bone.
  const work = mkdtempSync(join(tmpdir(), 'posetree-amc-'));
  const amcLines = readFileSync(amc, 'utf8').split('\n').slice(0, 40);
  amcLines[20] = 'lradius 30.2 x';
  writeFileSync(join(work, 'bad.amc'), amcLines.join('\n'));
  await choose(join(work, 'bad.amc'));
  await expectError("bad.amc:21: bone 'lradius' has 2 values, its dof list in the ASF has 1");
  amcLines[20] = 'lradius x';
  writeFileSync(join(work, 'bad.amc'), amcLines.join('\n'));
  await choose(join(work, 'bad.amc'));
  await expectError("bad.amc:21: 'x' is not a number");
  const asfText = readFileSync(asf, 'utf8');
  const lengthLine = asfText.split('\n').findIndex((l) => /^\s*length\s/.test(l)) + 1;
  writeFileSync(join(work, 'bad.asf'), asfText.replace(/^(\s*length\s+)\S+/m, '$1oops'));
  await choose(join(work, 'bad.asf'), amc);
  await expectError(`bad.asf:${lengthLine}: 'oops' is not a number`);
  writeFileSync(join(work, 'nowrist.asf'), asfText.replace(/\blwrist\b/g, 'lcarpus'));
  await choose(join(work, 'nowrist.asf'), amc);
  await expectError('nowrist.asf: the skeleton has no bone lwrist, which the 16-joint model needs');
  const bvhLines = readFileSync(bvh, 'utf8').split('\n');
  const firstFrame = bvhLines.findIndex((l) => l.startsWith('Frame Time:')) + 1;
  bvhLines[firstFrame] = bvhLines[firstFrame].replace(/^\s*\S+/, 'x');
  writeFileSync(join(work, 'bad.bvh'), bvhLines.join('\n'));
  await choose(join(work, 'bad.bvh'));
  await expectError(`bad.bvh:${firstFrame + 1}: BVH: "x" is not a number`);
  assert.ok(await page.$eval('#example', (e) => e.hidden), 'no query from a broken file');
  rmSync(work, { recursive: true });

  // 5. The preference slider re-clusters the selected branch as Recluster does, and moving it
  //    changes the cluster count.
  const recluster = async (value) => {
    await page.$eval('#preference', (e, v) => { e.value = v; e.dispatchEvent(new Event('input')); }, String(value));
    await page.waitForFunction((v) => Math.abs(window.posetreeViewer.reclusterFactor - Math.pow(10, (v - 50) / 25)) < 1e-12, { timeout: 60000 }, value);
    await idle();
    const { count, factor } = await page.evaluate(() => ({ count: window.posetreeViewer.clusterCount, factor: window.posetreeViewer.reclusterFactor }));
    const answer = ask(['recluster', '--region', String(branch), '--preference-factor', String(factor)]);
    assert.equal(count, answer.clusters.length, `clusters at factor ${factor}`);
    const exemplars = (await listed()).map((r) => [r.clip, r.frame]);
    assert.deepEqual(exemplars, answer.clusters.map((c) => [c.exemplar.clip, c.exemplar.frame]), 'each cluster\'s exemplar');
    // Each cluster's size in words: "1 member", "2 members".
    assert.deepEqual((await listed()).map((r) => r.note), answer.clusters.map((c) => `${c.members.length} member${c.members.length === 1 ? '' : 's'}`));
    return count;
  };
  const few = await recluster(95), many = await recluster(20);
  assert.ok(many > few, `a lower preference factor gives more clusters (${many} > ${few})`);
  await shot(page, 'motion-view-recluster');

  // 6. Errors show as text: the daemon's (k = 0), the gateway's (k above max_k; a malformed frame;
  //    one above max_message_bytes; one above the WebSocket's cap), and a daemon that is down.
  await setInput('#knn-k', 0);
  await page.click('#motions .motion[data-index="0"] button.knn');
  await expectError('InvalidArgument: knn: k = 0, must be 1..1000');
  await setInput('#knn-k', 5000);
  await page.click('#motions .motion[data-index="0"] button.knn');
  await expectError('Oversized: gateway: knn: k 5000 is above the daemon\'s max_k 1000');
  await page.evaluate(() => window.posetreeViewer.socket.ws.send(new Uint8Array([1, 2, 3, 4, 5, 6, 7, 8, 9])));
  await expectError('Malformed: gateway: a frame of 9 bytes is not a verifiable posetree request');
  await page.evaluate(() => window.posetreeViewer.socket.ws.send(new Uint8Array(5 << 20)));
  await expectError('Oversized: gateway: a request of 5242880 bytes is above the daemon\'s max_message_bytes 4194304');
  await page.evaluate(() => window.posetreeViewer.socket.ws.send(new Uint8Array(17 << 20)));
  // Beast answers close 1009; a browser still sending the frame may see the reset first (1006).
  await expectError('the gateway closed the connection (code 10');
  await shot(page, 'errors');
  await stop(daemon);
  await setInput('#knn-k', 5);
  await page.click('#motions .motion[data-index="0"] button.knn');  // reconnects, the daemon is gone
  await expectError('gateway: no daemon reachable');
  assert.ok((await page.$eval('#tree', (e) => e.querySelector('canvas') !== null)), 'the page keeps its views');
  await shot(page, 'daemon-down');
  // A page opened while the daemon is down says so instead of staying blank.
  await page.reload();
  await page.waitForFunction(() => document.querySelector('#tree-title').textContent.includes('no index'), { timeout: 20000 });
  assert.match(await errorText(), /Internal: gateway: no daemon reachable/);
  await shot(page, 'opened-daemon-down');
  assert.deepEqual(consoleErrors, [], 'no uncaught errors in the page');
  console.log(`viewer: ${tree.leaves} leaves (${atStart.glyphs} glyphs at zoom 1, ${zoomed.glyphs} at 8); rings of leaves ${leaf}, ${other}; branch ${branch} with ${region.segments.length} segments; ` +
              `knn 5 in order; clusters ${few} -> ${many}; errors shown (${(await errorText()).length} chars)`);
} catch (e) {
  failed = true;
  console.error(e);
} finally {
  await browser.close();
  await stop(gateway);
  await stop(daemon);
}

// 7. A hierarchy: a leaf of the top tree opens its own tree (the protocol's TreeRef).
if (!failed) {
  const levels = await startDaemon(env.POSETREED, env.POSETREE_LEVELS_INDEX);
  const gw = await startGateway(env.POSETREE_WEB, levels.endpoint, dist);
  const b2 = await launch(puppeteer, chromium);
  try {
    const page = await b2.newPage();
    await page.goto(gw.url);
    await page.waitForFunction(() => window.posetreeViewer?.firstTreeMs > 0, { timeout: 60000 });
    await page.waitForFunction(() => window.posetreeViewer.busy === 0);
    const top = cli(env.POSETREE_CLI, levels.endpoint, ['tree']);
    assert.ok(top.leaf_level >= 1, 'the levels index has a top level');
    const marks = () => page.evaluate(() => window.posetreeViewer.treeView.glyphCount() + window.posetreeViewer.treeView.dotCount());
    assert.equal(await marks(), top.leaves);
    const [x, y] = await page.evaluate(() => window.posetreeViewer.treeView.leafPage(0));
    await page.mouse.click(x, y);
    await page.waitForSelector('#open-tree:not([hidden])');
    await page.waitForFunction(() => window.posetreeViewer.busy === 0);
    await page.click('#open-tree');
    await page.waitForFunction(() => window.posetreeViewer.tree()?.ref !== null, { timeout: 30000 });
    await page.waitForFunction(() => window.posetreeViewer.busy === 0);
    const sub = cli(env.POSETREE_CLI, levels.endpoint, ['tree', '--level', String(top.leaf_level), '--node', String(top.leaf_nodes[0])]);
    assert.equal(await marks(), sub.leaves);
    assert.equal(await page.evaluate(() => window.posetreeViewer.tree().leafCount), sub.leaves);
    await shot(page, 'hierarchy-subtree');
    console.log(`hierarchy: top ${top.leaves} leaves, leaf 0 opens a tree of ${sub.leaves}`);
  } catch (e) {
    failed = true;
    console.error(e);
  } finally {
    await b2.close();
    await stop(gw);
    await stop(levels);
  }
}
process.exit(failed ? 1 : 0);

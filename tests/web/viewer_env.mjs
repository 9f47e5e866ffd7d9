// Starts what the viewer's browser tests and benchmark need: posetreed on an index, posetree-web
// in front of it, headless Chromium (Debian's) through puppeteer-core; skips (exit 77) without them.
import { execFileSync, spawn } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

export const kSkip = 77;

export function need(names) {
  for (const n of names) if (!process.env[n]) { console.error(`missing environment variable ${n}`); process.exit(2); }
  return Object.fromEntries(names.map((n) => [n, process.env[n]]));
}

// puppeteer-core from the viewer's npm ci and the system Chromium, or a skip with the reason.
export function browserOrSkip(viewerDir) {
  const chromium = process.env.CHROMIUM || '/usr/bin/chromium';
  if (!existsSync(chromium)) { console.log(`SKIP: no Chromium at ${chromium} (apt-get install chromium; .ci/install-deps.sh does)`); process.exit(kSkip); }
  if (!existsSync(join(viewerDir, 'dist', 'viewer.js'))) { console.log(`SKIP: the viewer was not built (no node/npm at configure time): ${viewerDir}/dist`); process.exit(kSkip); }
  const require = createRequire(join(viewerDir, 'package.json'));
  let puppeteer;
  try { puppeteer = require('puppeteer-core'); } catch (e) { console.log(`SKIP: no puppeteer-core under ${viewerDir}/node_modules: ${e.message}`); process.exit(kSkip); }
  return { chromium, puppeteer };
}

async function waitForFile(path, child, what) {
  for (let i = 0; i < 400; ++i) {
    if (existsSync(path) && readFileSync(path, 'utf8').trim()) return readFileSync(path, 'utf8').trim();
    if (child.exitCode !== null) throw new Error(`${what} exited with ${child.exitCode}`);
    await new Promise((r) => setTimeout(r, 50));
  }
  throw new Error(`${what} did not start`);
}

export async function startDaemon(posetreed, index) {
  const work = mkdtempSync(join(tmpdir(), 'posetree-web-'));
  const ready = join(work, 'endpoint');
  const child = spawn(posetreed, ['--index', index, '--bind', 'tcp://127.0.0.1:*', '--ready-file', ready, '--log-level', 'warn'], { stdio: ['ignore', 'ignore', 'inherit'] });
  return { child, endpoint: await waitForFile(ready, child, 'posetreed') };
}

export async function startGateway(gateway, endpoint, staticDir, extra = []) {
  const work = mkdtempSync(join(tmpdir(), 'posetree-web-'));
  const ready = join(work, 'url');
  const child = spawn(gateway, ['--connect', endpoint, '--listen', '127.0.0.1:0', '--static', staticDir, '--ready-file', ready, ...extra], { stdio: ['ignore', 'ignore', 'inherit'] });
  return { child, url: await waitForFile(ready, child, 'posetree-web') };
}

export function stop(proc) {
  if (proc.child.exitCode === null) proc.child.kill('SIGTERM');
  return new Promise((r) => (proc.child.exitCode !== null ? r() : proc.child.once('exit', r)));
}

// The CLI's --json answer, what the browser's must equal.
export function cli(posetree, endpoint, args) {
  return JSON.parse(execFileSync(posetree, ['--connect', endpoint, '--json', ...args], { encoding: 'utf8' }));
}

// Chromium without a GPU: WebGL on SwiftShader (software).
// Without the omnibox popup's WebUI: headless Chromium loads it for every window (every browser
// context) it opens, and its ~1.4 s of script parsing took one of this machine's two cores while
// the page under test loaded. A person's browser has it loaded before they open the viewer.
export async function launch(puppeteer, chromium, width = 1400, height = 900) {
  const browser = await puppeteer.launch({
    executablePath: chromium, headless: true,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
           '--disable-features=PreloadTopChromeWebUI,WebUIOmniboxPopup,WebUIOmniboxAimPopup',
           `--window-size=${width},${height}`],
    defaultViewport: { width, height },
  });
  return browser;
}

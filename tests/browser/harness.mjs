// Serves dist/ (or $FTC_DIST: benchmarks compare two builds) at /app/ (a sub-path, as a documentation site would) and the
// fixtures at /site/, and starts Debian's Chromium through playwright-core.
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { execSync } from 'node:child_process';
import os from 'node:os';
import { chromium } from 'playwright-core';

const here = path.dirname(new URL(import.meta.url).pathname);
const root = path.resolve(here, '../..');
const types = { '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm', '.css': 'text/css', '.json': 'application/json', '.png': 'image/png' };

export function serve() {
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://x');
    let file = null;
    if (url.pathname.startsWith('/app/')) file = path.join(process.env.FTC_DIST || path.join(root, 'dist'), url.pathname.slice(5) || 'index.html');
    else if (url.pathname.startsWith('/site/')) file = path.join(here, 'fixtures', url.pathname.slice(6));
    if (file && file.endsWith('/')) file += 'index.html';
    if (!file || !fs.existsSync(file) || !fs.statSync(file).isFile()) { res.writeHead(404); res.end('not found'); return; }
    res.writeHead(200, { 'content-type': types[path.extname(file)] || 'application/octet-stream', 'cache-control': 'no-store' });
    fs.createReadStream(file).pipe(res);
  });
  return new Promise((ok) => server.listen(0, '127.0.0.1', () => ok({ server, base: `http://127.0.0.1:${server.address().port}` })));
}

export async function launch() {
  const exe = process.env.CHROMIUM || execSync('command -v chromium').toString().trim();
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'ftc-chromium-'));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: exe,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync'],
    viewport: { width: 1280, height: 900 },
    deviceScaleFactor: 1,
  });
  return context;
}

/// Opens a page and collects console errors, page errors and foreign requests;
/// `init`, if given, runs in the page before its own scripts.
export async function open(context, base, url, init) {
  const page = await context.newPage();
  if (init) await page.addInitScript(init);
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push('console: ' + m.text()); });
  page.on('pageerror', (e) => problems.push('pageerror: ' + e.message));
  page.on('request', (r) => { if (!r.url().startsWith(base) && !r.url().startsWith('data:') && !r.url().startsWith('blob:')) problems.push('foreign request: ' + r.url()); });
  await page.goto(base + url);
  return { page, problems };
}

/// The edits the benchmark and the trace make (../shared/bench/edit_cost.mjs's):
/// for each field, its label and its i-th value.
export const EDITS = {
  fault: { name: 'fault time', label: 'Fault time', value: (i) => String((2 + i * 0.4).toFixed(2)) },
  q: { name: 'q(s)', label: 'q(s)', value: (i) => `1/(${(0.005 + i * 0.002).toFixed(3)}s+1)` },
  g1: { name: 'G1(s)', label: 'G1(s)', value: (i) => `(s+${(3 + i * 0.1).toFixed(1)})/((s+1)(s+2))` },
};

/// The full page at 1400 × 1000, drawn once and left to settle: where the
/// benchmark and the trace measure edits. Returns the page and a CDP session.
export async function openForEdits(context, base) {
  const { page } = await open(context, base, '/app/');
  await page.setViewportSize({ width: 1400, height: 1000 });
  await framesAtLeast(page, '.ftc', 1);
  await page.waitForTimeout(1500);
  return { page, cdp: await context.newCDPSession(page) };
}

/// Waits until the handle `sel` has drawn its first frame and owes nothing more
/// (no request in flight or due, no full run owed to a preview).
export async function settled(page, sel = '.ftc', timeout = 20000) {
  await page.waitForFunction((s) => document.querySelector(s)?.getAttribute('data-busy') === '0'
    && Number(document.querySelector(s).getAttribute('data-frames')) >= 1, sel, { timeout });
}

/// Waits until the handle `sel` has drawn `frames` frames.
export async function framesAtLeast(page, sel, frames) {
  await page.waitForFunction(([s, n]) => {
    const e = document.querySelector(s);
    return e && Number(e.getAttribute('data-frames') || 0) >= n;
  }, [sel, frames], { timeout: 20000 });
}

// A plot is a canvas whose control went to the worker (or, without
// transferControlToOffscreen, one holding an opaque 2d context): either way its
// pixels are read by drawing it onto another 2D canvas (every canvas of the
// plot's .ftc-layers, in order: a new canvas waiting, hidden, after a worker
// restart has no picture yet and adds nothing).
// Inline in each function: the page's CSP forbids eval.

/// Count of non-white pixels of each plot under `sel`.
export async function inked(page, sel) {
  return page.$$eval(sel + ' .ftc-layers', (ls) => ls.map((l) => {
    const cs = l.querySelectorAll('canvas');
    const k = document.createElement('canvas'); k.width = cs[0].width; k.height = cs[0].height;
    const x = k.getContext('2d'); x.fillStyle = '#fff'; x.fillRect(0, 0, k.width, k.height);
    for (const c of cs) x.drawImage(c, 0, 0);
    const d = x.getImageData(0, 0, k.width, k.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] < 250 || d[i + 1] < 250 || d[i + 2] < 250) n++;
    return n;
  }));
}

/// A cheap fingerprint of every plot under `sel`.
export async function fingerprint(page, sel) {
  return page.$$eval(sel + ' .ftc-layers', (ls) => ls.map((l) => {
    const cs = l.querySelectorAll('canvas');
    const k = document.createElement('canvas'); k.width = cs[0].width; k.height = cs[0].height;
    const x = k.getContext('2d'); x.fillStyle = '#fff'; x.fillRect(0, 0, k.width, k.height);
    for (const c of cs) x.drawImage(c, 0, 0);
    const d = x.getImageData(0, 0, k.width, k.height).data;
    let h = 0;
    for (let i = 0; i < d.length; i += 16) h = (h * 31 + d[i]) >>> 0;
    return h;
  }).join(','));
}

// The built playground (dist/, from `trunk build --release`) in Debian's headless
// Chromium: the page, its errors, its URL, its presets, the widgets and the docs page.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { serve, launch, open, framesAtLeast, inked, fingerprint } from './harness.mjs';

let server, base, context;

before(async () => {
  ({ server, base } = await serve());
  context = await launch();
});

after(async () => {
  await context?.close();
  server?.close();
});

/// Types into a field and waits for the frame that follows.
async function edit(page, label, value, sel = '.ftc') {
  const n = Number(await page.$eval(sel, (e) => e.getAttribute('data-frames') || 0));
  const input = page.locator(sel).getByLabel(label, { exact: true });
  await input.fill(value);
  await input.dispatchEvent('change');
  await framesAtLeast(page, sel, n + 1);
}

test('the page loads with no console error and every plot draws', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await framesAtLeast(page, '.ftc', 1);
  const ink = await inked(page, '.ftc');
  assert.equal(ink.length, 5, 'five plots');
  for (const n of ink) assert.ok(n > 2000, `a canvas with drawn pixels (${ink})`);
  // Inputs carry their visible labels as accessible names.
  for (const l of ['G1(s)', 'G2(s)', 'q(s)', 'Q(s)', 'r1(t)', 'r2(t)', 'Fault time', 'Fault mode', 'Severity', 'Horizon', 'Sample step']) {
    assert.equal(await page.getByLabel(l, { exact: true }).count(), 1, l);
  }
  assert.match(await page.textContent('.ftc-metrics'), /predicted 0\.0108/);
  assert.match(await page.textContent('.ftc-metrics'), /u2\(t_f\+\)-74\.9/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('typing a new G1 changes the plots', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await framesAtLeast(page, '.ftc', 1);
  const before = await fingerprint(page, '.ftc');
  await edit(page, 'G1(s)', '2/(s+0.5)');
  assert.notEqual(await fingerprint(page, '.ftc'), before);
  assert.match(await page.textContent('.ftc-panel'), /2\/\(s \+ 0\.5\)/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a bad G1 shows its message at the right place, and fixing it recovers', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await framesAtLeast(page, '.ftc', 1);
  await edit(page, 'G1(s)', '(s+3)/((s+1)(s+2)');
  const msg = page.locator('.ftc-field[data-field=g1] .ftc-msg');
  assert.match(await msg.textContent(), /never closed/);
  assert.equal(await msg.locator('mark').textContent(), '(');
  // The marked range is the first '(' of the denominator, at byte 6.
  assert.equal(await msg.locator('.ftc-excerpt span').first().textContent(), '(s+3)/');
  assert.equal(await page.getByLabel('G1(s)', { exact: true }).getAttribute('aria-invalid'), 'true');
  assert.ok(await page.$eval('.ftc', (e) => e.classList.contains('ftc-stale')), 'plots marked stale');
  for (const n of await inked(page, '.ftc')) assert.ok(n > 2000, 'last good plots stay');
  // Other fields' messages stay empty.
  assert.equal(await page.locator('.ftc-field[data-field=q] .ftc-msg').textContent(), '');
  await edit(page, 'G1(s)', '(s+3)/((s+1)(s+2))');
  assert.equal(await msg.textContent(), '');
  assert.ok(!(await page.$eval('.ftc', (e) => e.classList.contains('ftc-stale'))));
  // A design error names the field too: q = 1 makes q/G2 improper.
  await edit(page, 'q(s)', '1');
  assert.match(await page.locator('.ftc-field[data-field=q] .ftc-msg').textContent(), /improper/);
  await edit(page, 'q(s)', '1/(0.01s+1)');
  assert.deepEqual(problems, []);
  await page.close();
});

test('the page survives a panic and the next edit works', async () => {
  const { page } = await open(context, base, '/app/');
  await framesAtLeast(page, '.ftc', 1);
  const err = await page.evaluate(() => { try { window.__ftcDebugPanic(); return null; } catch (e) { return String(e); } });
  assert.ok(err, 'the panic surfaced as an exception');
  assert.match(await page.textContent('.ftc-status'), /Something went wrong/);
  const before = await fingerprint(page, '.ftc');
  await edit(page, 'q(s)', '1/(0.2s+1)');
  assert.notEqual(await fingerprint(page, '.ftc'), before);
  await page.close();
});

test('the URL fragment round-trips, and back and forward work', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await framesAtLeast(page, '.ftc', 1);
  await edit(page, 'q(s)', '1/(0.05s+1)');
  await edit(page, 'Fault time', '7.5');
  const hash = await page.evaluate(() => location.hash);
  assert.match(hash, /q=1\/\(0\.05s%2B1\)/);
  assert.match(hash, /fault_time=7\.5/);
  // A fresh page with the link restores the scenario.
  const { page: p2 } = await open(context, base, '/app/' + hash);
  await framesAtLeast(p2, '.ftc', 1);
  assert.equal(await p2.getByLabel('q(s)', { exact: true }).inputValue(), '1/(0.05s+1)');
  assert.equal(await p2.getByLabel('Fault time', { exact: true }).inputValue(), '7.5');
  await p2.close();
  // Back undoes the fault-time edit.
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await page.goBack();
  await framesAtLeast(page, '.ftc', n + 1);
  assert.equal(await page.getByLabel('Fault time', { exact: true }).inputValue(), '10');
  assert.equal(await page.getByLabel('q(s)', { exact: true }).inputValue(), '1/(0.05s+1)');
  await page.goForward();
  await framesAtLeast(page, '.ftc', n + 2);
  assert.equal(await page.getByLabel('Fault time', { exact: true }).inputValue(), '7.5');
  assert.deepEqual(problems, []);
  await page.close();
});

test('the slider moves the fault time and redraws', async () => {
  const { page } = await open(context, base, '/app/');
  await framesAtLeast(page, '.ftc', 1);
  const before = await fingerprint(page, '.ftc');
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await page.getByLabel('Fault time (slider)').fill('4');
  await framesAtLeast(page, '.ftc', n + 1);
  assert.equal(await page.getByLabel('Fault time', { exact: true }).inputValue(), '4');
  assert.notEqual(await fingerprint(page, '.ftc'), before);
  await page.close();
});

test('a preset loads, with its warning', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await framesAtLeast(page, '.ftc', 1);
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await page.getByLabel('Preset').selectOption({ label: 'Non-minimum-phase G2 (warning)' });
  await framesAtLeast(page, '.ftc', n + 1);
  assert.equal(await page.getByLabel('G2(s)', { exact: true }).inputValue(), '(-s+6)/((s+4)(s+5))');
  assert.match(await page.textContent('.ftc-warnings'), /not minimum phase/);
  // The warning also stands under the field it is about.
  assert.match(await page.textContent('.ftc-field[data-field=g2] .ftc-msg'), /not minimum phase/);
  // The mismatch preset opens the section with the real plant's fields.
  const m = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await page.getByLabel('Preset').selectOption({ label: 'Plant–model mismatch' });
  await framesAtLeast(page, '.ftc', m + 1);
  assert.ok(await page.getByLabel('Real G2(s)', { exact: true }).isVisible());
  assert.equal(await page.getByLabel('Real G2(s)', { exact: true }).inputValue(), '1.1(s+6)/((s+4)(s+5))');
  assert.deepEqual(problems, []);
  await page.close();
});

test('downloads: CSV, scenario JSON and a PNG', async () => {
  const { page } = await open(context, base, '/app/');
  await framesAtLeast(page, '.ftc', 1);
  const [csv] = await Promise.all([page.waitForEvent('download'), page.getByRole('button', { name: 'Download CSV' }).click()]);
  assert.equal(csv.suggestedFilename(), 'ftc-traces.csv');
  const [json] = await Promise.all([page.waitForEvent('download'), page.getByRole('button', { name: 'Download scenario JSON' }).click()]);
  assert.equal(json.suggestedFilename(), 'ftc-scenario.json');
  const [png] = await Promise.all([page.waitForEvent('download'), page.getByRole('button', { name: /Download Fig\. 4.*PNG/ }).click()]);
  assert.equal(png.suggestedFilename(), 'ftc-fig4.png');
  await page.close();
});

test('two widgets on one page are independent; a bad attribute shows its message', async () => {
  const { page, problems } = await open(context, base, '/site/two-widgets.html');
  await framesAtLeast(page, '#a', 1);
  await framesAtLeast(page, '#b', 1);
  for (const n of [...await inked(page, '#a'), ...await inked(page, '#b')]) assert.ok(n > 1000);
  assert.equal((await inked(page, '#b')).length, 2);
  const b0 = await fingerprint(page, '#b');
  const a0 = await fingerprint(page, '#a');
  await edit(page, 'q(s)', '1/(0.4s+1)', '#a');
  assert.notEqual(await fingerprint(page, '#a'), a0);
  assert.equal(await fingerprint(page, '#b'), b0, 'the other widget is unchanged');
  // The bad widget's g1 has no visible input: the message goes to its status line, marked.
  await framesAtLeast(page, '#bad', 1);
  assert.match(await page.textContent('#bad .ftc-status:not(.ftc-note)'), /G1\(s\): the expression ends too early/);
  assert.equal(await page.textContent('#bad .ftc-status:not(.ftc-note) mark'), '+');
  // A read-only widget shows its inputs but does not take edits.
  await framesAtLeast(page, '#ro', 1);
  for (const i of await page.$$('#ro input')) assert.ok(await i.isDisabled());
  // An unknown plot name is said once and stays.
  assert.match(await page.textContent('#bad .ftc-note'), /unknown plot 'fig9'/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the docs page loads with no console error and every widget draws', async () => {
  const { page, problems } = await open(context, base, '/app/docs.html');
  const ids = await page.$$eval('ftc-playground', (es) => es.map((e) => '#' + e.id));
  assert.ok(ids.length >= 5);
  for (const id of ids) {
    await framesAtLeast(page, id, 1);
    for (const n of await inked(page, id)) assert.ok(n > 1000, id);
  }
  assert.deepEqual(problems, []);
  await page.close();
});

test('canvases follow the device pixel ratio and the window width', async () => {
  const { chromium } = await import('playwright-core');
  const { execSync } = await import('node:child_process');
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || execSync('command -v chromium').toString().trim(),
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  const ctx = await browser.newContext({ deviceScaleFactor: 2, viewport: { width: 1200, height: 900 } });
  const page = await ctx.newPage();
  await page.goto(base + '/app/');
  await framesAtLeast(page, '.ftc', 1);
  const sizes = () => page.$eval('.ftc canvas', (c) => [c.width, c.clientWidth, c.height, c.clientHeight, c.parentElement.clientWidth]);
  const [w, cw, h, ch] = await sizes();
  assert.equal(w, 2 * cw, 'backing store at twice the CSS width');
  assert.equal(h, 2 * ch);
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await page.setViewportSize({ width: 700, height: 900 });
  await framesAtLeast(page, '.ftc', n + 1);
  const [w2, cw2, , , parent2] = await sizes();
  assert.notEqual(cw2, cw, 'the canvas width changed with the window');
  assert.equal(cw2, parent2, 'and fills its container');
  assert.equal(w2, 2 * cw2);
  await browser.close();
});

test("issue 8's inputs answer within a second in the page, each on its field", async () => {
  // Each of these used to freeze the page for good or draw NaN.
  const cases = [
    ['#g1=1/(s%5E4%2B1)', 'g1', /unstable/],
    ['#g1=1/((s%5E2%2B1)(s%5E2%2B4))', 'g1', /unstable/],
    ['#q=1/(s%5E6%2B1)', 'q', /unstable/],
    // r1 is zero throughout: q changes nothing, r2 does.
    ['#r1=step(t-5e6)', null, null, ['r2(t)', 'cos(t)']],
    ['#r1=step(t-1e17)&fault_time=2&t_end=3', null, null, ['r2(t)', 'cos(t)']],
    ['#r1=step(t-1)&fault_time=2&t_end=3', null, null],
    ['#g1=(((s%5E40)%5E40)%5E40)', 'g1', /degree/, ['G1(s)', '(s+3)/((s+1)(s+2))']],
    ['#g1=(s%2B1)%5E6%2F(s%2B1)%5E7', null, null],
    ['#g2=(s-1e-8)%2F((s%2B1e-8)(s%2B1))', 'g2', /minimum phase/],
  ];
  for (const [hash, field, message, fix = ['q(s)', '1/(0.2s+1)']] of cases) {
    const { page, problems } = await open(context, base, '/app/' + hash);
    const t0 = Date.now();
    await framesAtLeast(page, '.ftc', 1);
    // The page answers: an evaluation round-trips through the main thread quickly.
    const elapsed = Date.now() - t0;
    assert.ok(elapsed < 5000, `${hash}: first frame after ${elapsed} ms`);
    const probe = Date.now();
    await page.evaluate(() => 1);
    assert.ok(Date.now() - probe < 1000, `${hash}: the page is responsive`);
    if (field) {
      assert.match(await page.locator(`.ftc-field[data-field=${field}] .ftc-msg`).textContent(), message, hash);
    }
    // No NaN reaches the metrics.
    assert.doesNotMatch(await page.textContent('.ftc-metrics'), /NaN/, hash);
    // The next edit works.
    const before = await fingerprint(page, '.ftc');
    await edit(page, fix[0], fix[1]);
    assert.notEqual(await fingerprint(page, '.ftc'), before, `${hash}: the next edit redraws`);
    assert.deepEqual(problems, [], hash);
    await page.close();
  }
});

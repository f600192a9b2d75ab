// The built playground (dist/, from `trunk build --release`) in Debian's headless
// Chromium: the page, its errors, its URL, its presets, the widgets and the docs page.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { serve, launch, open, framesAtLeast, settled, inked, fingerprint } from './harness.mjs';

let server, base, context;

before(async () => {
  ({ server, base } = await serve());
  context = await launch();
});

after(async () => {
  await context?.close();
  server?.close();
});

/// Types into a field and waits until the handle has answered everything it was asked.
async function edit(page, label, value, sel = '.ftc') {
  const n = Number(await page.$eval(sel, (e) => e.getAttribute('data-frames') || 0));
  const input = page.locator(sel).getByLabel(label, { exact: true });
  await input.fill(value);
  await input.dispatchEvent('change');
  await framesAtLeast(page, sel, n + 1);
  await page.waitForFunction((s) => document.querySelector(s)?.getAttribute('data-busy') === '0', sel, { timeout: 20000 });
}

test('the page loads with no console error and every plot draws', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await framesAtLeast(page, '.ftc', 1);
  const ink = await inked(page, '.ftc');
  assert.equal(ink.length, 6, 'six plots');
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
  // Under the field, the function as it was read: a product after a division
  // is the numerator's, as the echo shows (issue 22, item 8).
  const echo = page.locator('.ftc-field[data-field=g1] .ftc-echo');
  assert.equal(await echo.textContent(), '= 2/(s + 0.5)');
  await edit(page, 'G1(s)', '1/(2s+1)(s+3)');
  // (s+3)/(2s+1) with a monic denominator.
  assert.equal(await echo.textContent(), '= (0.5 s + 1.5)/(s + 0.5)');
  await edit(page, 'G1(s)', '1/(s+');
  assert.ok(await echo.evaluate((e) => e.classList.contains('ftc-stale-echo')), 'the last reading dimmed while the field has an error');
  await edit(page, 'G1(s)', '2/(s+0.5)');
  assert.ok(!(await echo.evaluate((e) => e.classList.contains('ftc-stale-echo'))));
  assert.equal(await echo.textContent(), '= 2/(s + 0.5)');
  // An error in another field: G1's new text has not been read by a run, so its echo is dimmed.
  await edit(page, 'Horizon', 'abc');
  await edit(page, 'G1(s)', '3/(s+1)');
  assert.ok(await echo.evaluate((e) => e.classList.contains('ftc-stale-echo')), 'not read yet: dimmed');
  await edit(page, 'Horizon', '20');
  assert.equal(await echo.textContent(), '= 3/(s + 1)');
  assert.ok(!(await echo.evaluate((e) => e.classList.contains('ftc-stale-echo'))));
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

test('a number field says what is wrong with its text instead of sanitising it; a tf() form is read', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await framesAtLeast(page, '.ftc', 1);
  const field = page.getByLabel('Fault time', { exact: true });
  assert.deepEqual([await field.getAttribute('type'), await field.getAttribute('inputmode')], ['text', 'decimal']);
  await edit(page, 'Fault time', '7,5');
  const msg = page.locator('.ftc-field[data-field=fault_time] .ftc-msg');
  assert.match(await msg.textContent(), /comma is not a decimal point here: write 7\.5/);
  assert.equal(await msg.locator('mark').textContent(), ',');
  assert.equal(await field.inputValue(), '7,5', 'the text stays as typed');
  await edit(page, 'Fault time', '\u22127');
  assert.match(await msg.textContent(), /fault time/i, 'a negative fault time is refused by name');
  await edit(page, 'Fault time', '7.5');
  assert.equal(await msg.textContent(), '');
  // MATLAB's and python-control's forms of a transfer function are read as typed.
  await edit(page, 'G1(s)', 'tf([1 3],[1 3 2])');
  assert.equal(await page.locator('.ftc-field[data-field=g1] .ftc-msg').textContent(), '');
  assert.ok(!(await page.$eval('.ftc', (e) => e.classList.contains('ftc-stale'))));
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
  // Typing: the slider follows once the full run answers, as a number ("1e1" is
  // 10 to the scenario, a text the slider cannot hold), takes a typed horizon as
  // its end, and holds a fault after the horizon there.
  const slider = () => page.getByLabel('Fault time (slider)').evaluate((s) => [s.max, s.value]);
  await page.getByLabel('Horizon', { exact: true }).fill('30');
  await page.getByLabel('Fault time', { exact: true }).fill('1e1');
  await settled(page);
  assert.deepEqual(await slider(), ['30', '10']);
  await page.getByLabel('Fault time', { exact: true }).fill('35');
  await settled(page);
  assert.deepEqual(await slider(), ['30', '30']);
  await page.close();
});

test('a parameter gets a slider; dragging it is an edit of every field that names it', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await framesAtLeast(page, '.ftc', 1);
  await edit(page, 'Parameters', 'k=1.2 in 0.5..2, tau=0.01');
  await edit(page, 'G1(s)', 'k*(s+3)/((s+1)(s+2))');
  await edit(page, 'q(s)', '1/(tau s+1)');
  assert.equal(await page.locator('.ftc-param-slider').count(), 2);
  const row = (i) => page.locator('.ftc-param').nth(i).evaluate((r) => r.textContent);
  assert.match(await row(0), /^k1\.2in G1\(s\)$/);
  assert.match(await row(1), /^tau0\.01in q\(s\)$/);
  // k's own range, 0.5..2, by steps; its end is k = 2.
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await page.getByLabel('parameter k (slider)').fill('1000');
  await framesAtLeast(page, '.ftc', n + 1);
  await settled(page);
  assert.equal(await page.getByLabel('Parameters', { exact: true }).inputValue(), 'k=2 in 0.5..2, tau=0.01');
  assert.match(await row(0), /^k2in G1\(s\)$/);
  const dragged = await fingerprint(page, '.ftc');
  // The same pictures as the expression with 2 typed in.
  await edit(page, 'G1(s)', '2*(s+3)/((s+1)(s+2))');
  assert.equal(await fingerprint(page, '.ftc'), dragged);
  assert.match(await row(0), /^k2unused$/);
  // tau's default range: a decade either side, by ratio: its start is 0.001.
  await page.getByLabel('parameter tau (slider)').fill('0');
  await settled(page);
  assert.equal(await page.getByLabel('Parameters', { exact: true }).inputValue(), 'k=2 in 0.5..2, tau=0.001');
  // A text that does not parse leaves the sliders as they are; its error shows at the field.
  await edit(page, 'Parameters', 'k=2 in 3..1, tau=0.001');
  assert.equal(await page.locator('.ftc-param-slider').count(), 2);
  assert.match(await page.textContent('.ftc-field[data-field="params"] .ftc-msg'), /LOW\.\.HIGH/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a link with a bad field keeps the rest, says what it left out, and recovers', async () => {
  const { page, problems } = await open(context, base, '/app/#g1=1%2F(s%2B1)&foo=bar&fault_time=abc');
  await settled(page);
  assert.equal(await page.getByLabel('G1(s)', { exact: true }).inputValue(), '1/(s+1)');
  assert.match(await page.textContent('.ftc-note'), /'foo' is not a field/);
  assert.match(await page.textContent('.ftc-field[data-field=fault_time] .ftc-msg'), /abc/);
  // The address keeps the link until the inputs are valid again.
  assert.equal(new URL(page.url()).hash, '#g1=1%2F(s%2B1)&foo=bar&fault_time=abc');
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await page.getByLabel('Fault time', { exact: true }).fill('6');
  // Each field is a form of its own (for the browser's autofill): Enter commits
  // the edit and submits nothing (a mark on the window outlives it).
  await page.evaluate(() => { window.__stayed = true; });
  await page.getByLabel('Fault time', { exact: true }).press('Enter');
  await framesAtLeast(page, '.ftc', n + 1);
  assert.equal(await page.evaluate(() => window.__stayed), true, 'Enter did not reload the page');
  await settled(page);
  assert.equal(await page.textContent('.ftc-field[data-field=fault_time] .ftc-msg'), '');
  await page.waitForFunction(() => location.hash.includes('fault_time=6') && location.hash.includes('g1=') && !location.hash.includes('foo'));
  assert.deepEqual(problems, []);
  await page.close();
});

test('a link that writes a default another way opens no section', async () => {
  const { page, problems } = await open(context, base, '/app/#noise_rms=0.0&fault_value=0.00&plant_g1=');
  await settled(page);
  assert.deepEqual(await page.$$eval('.ftc-advanced', (ds) => ds.map((d) => d.open)), [false, false]);
  await page.goto(base + '/app/#noise_rms=0.01');
  await settled(page);
  assert.equal(await page.$eval('.ftc-advanced[data-section=beyond]', (d) => d.open), true);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a preset loads, with its warning', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await framesAtLeast(page, '.ftc', 1);
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await page.getByLabel('Preset').selectOption({ label: 'Non-minimum-phase G2 (warning)' });
  await framesAtLeast(page, '.ftc', n + 1);
  assert.equal(await page.getByLabel('G2(s)', { exact: true }).inputValue(), '(-s+6)/((s+4)(s+5))');
  assert.notEqual(await page.getByLabel('Preset').inputValue(), '', 'the menu names the preset loaded');
  assert.match(await page.textContent('.ftc-warnings'), /not minimum phase/);
  // The warning also stands under the field it is about.
  assert.match(await page.textContent('.ftc-field[data-field=g2] .ftc-msg'), /not minimum phase/);
  // An edit makes the scenario the user's own: the menu no longer names the preset.
  await edit(page, 'q(s)', '1/(0.02s+1)');
  assert.equal(await page.getByLabel('Preset').inputValue(), '');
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
  // Built in the worker in chunks of 10,000 rows: every sample once, in order,
  // across the chunks' seams (0–20 s at 1 ms: 20,001 rows, three chunks).
  const lines = fs.readFileSync(await csv.path(), 'utf8').trimEnd().split('\n');
  assert.equal(lines[0], 't,r1,r2,u1,u2,y,y_nominal,y_uncompensated,d_hat,g1u1,g2u2');
  assert.equal(lines.length, 1 + 20001);
  const rows = lines.slice(1).map((l) => l.split(',').map(Number));
  rows.forEach((r, k) => {
    assert.equal(r.length, 11, `row ${k}`);
    assert.ok(r.every(Number.isFinite), `row ${k}`);
    assert.ok(Math.abs(r[0] - k * 0.001) < 1e-12, `t at row ${k}`);
  });
  // y_nominal (no fault, so continuous) carries on across each seam.
  for (const k of [9999, 10000, 19999]) assert.ok(Math.abs(rows[k + 1][6] - rows[k][6]) < 0.01, `y_nominal continuous at ${k}`);
  const [json] = await Promise.all([page.waitForEvent('download'), page.getByRole('button', { name: 'Download scenario JSON' }).click()]);
  assert.equal(json.suggestedFilename(), 'ftc-scenario.json');
  // The file `ftc --scenario` reads: every main field, numbers as numbers.
  const file = JSON.parse(fs.readFileSync(await json.path(), 'utf8'));
  assert.equal(file.g1, '(s+3)/((s+1)(s+2))');
  assert.equal(file.Q, '0');
  assert.equal(file.dt, 0.001);
  assert.equal(file.fault_mode, 'output-loss');
  const [png] = await Promise.all([page.waitForEvent('download'), page.getByRole('button', { name: /Download Fig\. 4.*PNG/ }).click()]);
  assert.equal(png.suggestedFilename(), 'ftc-fig4.png');
  await page.close();
});

test('an edit queued behind long CSV files is not blamed for their time', async () => {
  // 499,501 samples: each file is about 100 MB, built in the worker in chunks.
  const { page, problems } = await open(context, base, '/app/#t_end=99.9&dt=0.0002');
  await framesAtLeast(page, '.ftc', 1);
  const idle = () => page.waitForFunction(() => document.querySelector('.ftc').getAttribute('data-busy') === '0', null, { timeout: 60000 });
  await idle();
  const csv = page.getByRole('button', { name: 'Download CSV' });
  // The worker's own time for one file, read inside the worker.
  const worker = page.workers()[0];
  await worker.evaluate(() => {
    const handle = self.onmessage; const post = self.postMessage.bind(self);
    // The protocol's envelope: {kind: 'Csv', body: bytes, seq, blob} (src/web/protocol.rs).
    const isCsv = (m) => !!(m && m.kind === 'Csv');
    self.onmessage = (e) => { if (isCsv(e.data)) self.__csvStart = performance.now(); handle(e); };
    self.postMessage = (m, t) => { if (isCsv(m)) self.__csvMs = performance.now() - self.__csvStart; return post(m, t); };
  });
  await Promise.all([page.waitForEvent('download', { timeout: 60000 }), csv.click()]);
  const one = await worker.evaluate(() => self.__csvMs);
  assert.ok(Number.isFinite(one) && one > 0, `the worker's time for one file was read (${one})`);
  // Enough files that the worker is busy past the 2 s budget before it reaches the run.
  const files = Math.min(12, Math.ceil(2500 / Math.max(one, 50)) + 1);
  const before = await page.$eval('.ftc-metrics', (e) => e.textContent);
  const t0 = Date.now();
  // The clicks and the edit in one task: the run is posted right behind the files.
  await page.evaluate((n) => {
    const button = [...document.querySelectorAll('.ftc-toolbar button')].find((b) => b.textContent === 'Download CSV');
    for (let i = 0; i < n; i++) button.click();
    const q = document.querySelector('.ftc-field[data-field=q] input');
    q.value = '1/(0.05s+1)';
    q.dispatchEvent(new Event('input', { bubbles: true }));
    q.dispatchEvent(new Event('change', { bubbles: true }));
  }, files);
  await idle();
  const waited = Date.now() - t0;
  const said = (await page.textContent('.ftc-status')) + (await page.locator('.ftc-field[data-field=q] .ftc-msg').textContent());
  // The edit did wait past the watchdog's 2 s budget behind the files, and was not blamed.
  assert.ok(waited > 2000, `queued behind ${files} files for ${waited} ms only (one took ${one} ms)`);
  assert.doesNotMatch(said, /too long/, `queued behind ${files} files (${waited} ms; one took ${one} ms)`);
  assert.notEqual(await page.$eval('.ftc-metrics', (e) => e.textContent), before, 'the edit ran');
  assert.deepEqual(problems, []);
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
  // A widget says each warning once: under its field when it shows the field.
  await edit(page, 'G1(s)', '1/(s-1)', '#b');
  const said = (await page.textContent('#b .ftc')).split('G1 is unstable').length - 1;
  assert.equal(said, 1, 'the warning stands once in the widget');
  assert.match(await page.textContent('#b .ftc-field[data-field=g1] .ftc-msg'), /G1 is unstable/);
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

test('each lesson of the course flips its goal to met when its widget is set to a known solution', async () => {
  const { page, problems } = await open(context, base, '/app/docs.html');
  const solutions = [
    ['#lesson-q-family', 'Q(s)', '0.5/(s+10)'],
    ['#lesson-exact-estimate', 'Q(s)', '0'],
    ['#lesson-effort', 'q(s)', '1/(0.02s+1)^2'],
    ['#lesson-hf-gain', 'q(s)', '1/(0.02s+1)^2'],
    ['#lesson-noise', 'q(s)', '1/(0.02s+1)^2'],
  ];
  assert.equal(await page.$$eval('section.lesson', (s) => s.length), solutions.length);
  const goal = (id) => page.$eval(id, (e) => [e.getAttribute('data-goal-met'), e.shadowRoot.querySelector('.ftc-goal').textContent]);
  for (const [id, label, value] of solutions) {
    await page.waitForFunction((s) => { const e = document.querySelector(s); return e?.getAttribute('data-busy') === '0' && e.hasAttribute('data-goal-met'); }, id, { timeout: 30000 });
    const [met0, text0] = await goal(id);
    assert.equal(met0, '0', `${id} starts unmet: ${text0}`);
    assert.match(text0, /^Goal not met yet: /);
    await edit(page, label, value, id);
    const [met, text] = await goal(id);
    assert.equal(met, '1', `${id} with ${value}: ${text}`);
    assert.match(text, /^Goal met: ✓/);
    assert.ok(!text.includes('✗'), text);
  }
  // Each lesson has its two notes.
  assert.equal(await page.$$eval('section.lesson details summary', (s) => s.map((x) => x.textContent).join('|')),
    Array(solutions.length).fill('What to try|Show the math').join('|'));
  // An author's typo in a goal is said on the widget, with the part at fault.
  await page.evaluate(() => {
    const w = document.createElement('ftc-playground');
    w.id = 'typo'; w.setAttribute('plots', 'fig4'); w.setAttribute('goal', 'max_eror < 0.05');
    document.body.append(w);
  });
  await framesAtLeast(page, '#typo', 1);
  const note = await page.$eval('#typo', (e) => e.shadowRoot.querySelector('.ftc-note').textContent);
  assert.match(note, /goal: unknown quantity 'max_eror'.*\(at 'max_eror'\)/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('while an input moves the plots show a preview that says so, refined to the full step once it rests', async () => {
  // The rest before the full run (150 ms) stretched to 1.5 s, as below: a loaded
  // machine cannot land the full run before the preview is read.
  const stretch = () => { const st = window.setTimeout; window.setTimeout = (f, ms, ...a) => st(f, ms === 150 ? 1500 : ms, ...a); };
  const { page, problems } = await open(context, base, '/app/', stretch);
  await settled(page);
  const metrics = () => page.$eval('.ftc-metrics', (e) => e.textContent);
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  const p = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-previews') || 0));
  const before = await metrics();
  // An input event (typing, a drag), no change event: a preview first.
  await page.getByLabel('Fault time', { exact: true }).fill('7.3');
  await page.waitForFunction((k) => Number(document.querySelector('.ftc').getAttribute('data-previews') || 0) > k, p);
  // One read (the full run follows 1.5 s after the preview here): metrics read off 1
  // sample in k would miss u2's peak, so the last full run's stay, marked.
  const during = await page.$eval('.ftc', (e) => [e.classList.contains('ftc-preview'), e.getAttribute('data-busy'),
    e.querySelector('.ftc-metrics').textContent, getComputedStyle(e.querySelector('.ftc-metrics h2'), '::after').content]);
  assert.deepEqual(during.slice(0, 3), [true, '1', before], 'a preview is marked, the handle still owes the full run, the metrics wait for it');
  assert.match(during[3], /last full run's; refining/);
  await framesAtLeast(page, '.ftc', n + 1);
  await page.waitForFunction(() => document.querySelector('.ftc').getAttribute('data-busy') === '0');
  assert.deepEqual(await page.$eval('.ftc', (e) => [e.classList.contains('ftc-preview'), e.classList.contains('ftc-metrics-behind')]), [false, false]);
  const refined = [await metrics(), await fingerprint(page, '.ftc')];
  assert.notEqual(refined[0], before, 'the full run writes its own metrics');
  // The same scenario opened from a link, never previewed, gives the same metrics and pixels.
  const { page: p2 } = await open(context, base, '/app/#fault_time=7.3');
  await settled(p2);
  assert.equal(Number(await p2.$eval('.ftc', (e) => e.getAttribute('data-previews') || 0)), 0);
  assert.deepEqual([await p2.$eval('.ftc-metrics', (e) => e.textContent), await fingerprint(p2, '.ftc')], refined);
  assert.deepEqual(problems, []);
  await page.close();
  await p2.close();
});

test('a preview draws only the plots in view; a plot out of view is drawn by the full run, or at once when it scrolls into view', async () => {
  // The rest before the full run (REST_MS, 150 ms) is stretched to 1.5 s in this
  // page only, so that a loaded machine cannot land the full run before a read
  // of the preview (CI ran this test beside the build of the next one).
  const stretch = () => { const st = window.setTimeout; window.setTimeout = (f, ms, ...a) => st(f, ms === 150 ? 1500 : ms, ...a); };
  const { page, problems } = await open(context, base, '/app/', stretch);
  await page.setViewportSize({ width: 1000, height: 250 });
  await settled(page);
  await page.waitForTimeout(300);
  // The effort plot is below the fold; Figure 4 is scrolled into view.
  await page.$eval('.ftc-plot[data-plot=fig4]', (e) => e.scrollIntoView({ block: 'start' }));
  await page.waitForTimeout(300);
  const hash = (key) => `(() => { const c = document.querySelector('.ftc-plot[data-plot=${key}] canvas');
    const k = document.createElement('canvas'); k.width = c.width; k.height = c.height; const x = k.getContext('2d');
    x.drawImage(c, 0, 0); const d = x.getImageData(0, 0, k.width, k.height).data; let h = 0;
    for (let i = 0; i < d.length; i += 16) h = (h * 31 + d[i]) >>> 0; return h; })()`;
  const inView = (key) => page.$eval(`.ftc-plot[data-plot=${key}] canvas`, (c) => { const r = c.getBoundingClientRect(); return r.bottom > 0 && r.top < innerHeight; });
  assert.deepEqual([await inView('fig4'), await inView('effort')], [true, false], 'Figure 4 in view, the effort plot not');
  const cdp = await page.context().newCDPSession(page);
  const both = async () => JSON.parse((await cdp.send('Runtime.evaluate', { expression:
    `JSON.stringify([document.querySelector('.ftc').classList.contains('ftc-preview'), ${hash('fig4')}, ${hash('effort')}])`, returnByValue: true })).result.value);
  const previews = () => page.$eval('.ftc', (e) => Number(e.getAttribute('data-previews') || 0));
  // Types `value` into q and reads both plots in one evaluation as soon as the
  // preview is shown: null when the full run (150 ms after) had already landed.
  const typed = async (value) => {
    const p = await previews();
    // An input event without focus (a fill would scroll the field, and the plots, away).
    await page.getByLabel('q(s)', { exact: true }).evaluate((e, v) => { e.value = v; e.dispatchEvent(new Event('input', { bubbles: true })); }, value);
    await page.waitForFunction((k) => Number(document.querySelector('.ftc').getAttribute('data-previews') || 0) > k, p);
    const r = await both();
    return r[0] ? r : null;
  };
  const settle = () => page.waitForFunction(() => document.querySelector('.ftc').getAttribute('data-busy') === '0');
  // A slow machine may land the full run before the read: a few tries, one must see the preview.
  let seen = 0;
  for (const [i, tau] of ['0.3', '0.2', '0.15', '0.25'].entries()) {
    const [, fig4, effort] = await both();
    const during = await typed(`1/(${tau}s+1)`);
    if (during) {
      assert.deepEqual([during[1] !== fig4, during[2]], [true, effort], 'the preview redrew Figure 4, not the plot out of view');
      seen++;
    }
    await settle();
    assert.ok((await both())[2] !== effort, 'the full run drew the plot out of view');
    if (seen && i >= 1) break;
  }
  assert.ok(seen > 0, 'a preview was read before its full run');
  // Scrolled into view while a preview shows, the plot is drawn at once, by a
  // redraw that answers as a preview (data-previews counts it), before the full run.
  let drawnOnSight = false;
  for (const tau of ['0.05', '0.07', '0.09', '0.11']) {
    const effort = (await both())[2];
    const during = await typed(`1/(${tau}s+1)`);
    if (during && during[2] === effort) {
      const p = await previews();
      await page.$eval('.ftc-plot[data-plot=effort]', (e) => e.scrollIntoView({ block: 'start' }));
      const at = await page.waitForFunction((old) => {
        const c = document.querySelector('.ftc-plot[data-plot=effort] canvas');
        const k = document.createElement('canvas'); k.width = c.width; k.height = c.height; const x = k.getContext('2d');
        x.drawImage(c, 0, 0); const d = x.getImageData(0, 0, k.width, k.height).data; let h = 0;
        for (let i = 0; i < d.length; i += 16) h = (h * 31 + d[i]) >>> 0;
        return h !== old && [Number(document.querySelector('.ftc').getAttribute('data-previews') || 0)];
      }, effort, { polling: 'raf' }).then((h) => h.jsonValue());
      drawnOnSight ||= at[0] > p;
    }
    await settle();
    if (drawnOnSight) break;
    await page.$eval('.ftc-plot[data-plot=fig4]', (e) => e.scrollIntoView({ block: 'start' }));
    await page.waitForTimeout(300);
  }
  assert.ok(drawnOnSight, 'a plot scrolled into view during a preview was drawn before the full run');
  await page.waitForTimeout(300);
  const shown = await both();
  const last = await page.getByLabel('q(s)', { exact: true }).inputValue();
  // The same scenario from a link at the same size: the same pixels in both plots.
  const { page: q2 } = await open(context, base, '/app/#q=' + encodeURIComponent(last));
  await q2.setViewportSize({ width: 1000, height: 250 });
  await settled(q2);
  await q2.waitForTimeout(300);
  const c2 = await q2.context().newCDPSession(q2);
  const ref = JSON.parse((await c2.send('Runtime.evaluate', { expression: `JSON.stringify([${hash('fig4')}, ${hash('effort')}])`, returnByValue: true })).result.value);
  assert.deepEqual(shown.slice(1), ref, 'both plots show the settled scenario');
  assert.deepEqual(problems, []);
  await page.close();
  await q2.close();
});

test('live mode: start, break, repair, stop, and the link replays the live traces', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await settled(page);
  const liveT = () => page.$eval('.ftc', (e) => Number(e.getAttribute('data-live-t') || -1));
  const until = (t) => page.waitForFunction((x) => Number(document.querySelector('.ftc').getAttribute('data-live-t') || -1) >= x, t, { timeout: 20000 });
  const csvOf = async (p) => {
    const [d] = await Promise.all([p.waitForEvent('download'), p.getByRole('button', { name: 'Download CSV' }).click()]);
    return (await import('node:fs')).readFileSync(await d.path(), 'utf8');
  };
  await page.getByLabel('Live speed').selectOption('5');
  await page.getByRole('button', { name: 'Live' }).click();
  assert.equal(await page.getByRole('button', { name: 'Repair' }).isDisabled(), true, 'nothing to repair yet');
  await until(3);
  // What does not follow the clock says whose it is.
  for (const key of ['fig2', 'fig3', 'bode']) {
    assert.match(await page.$eval(`.ftc-plot[data-plot=${key}]`, (e) => getComputedStyle(e, '::after').content), /last batch run/, key);
  }
  assert.match(await page.$eval('.ftc-metrics h2', (e) => getComputedStyle(e, '::after').content), /last batch run/);
  const f0 = await page.$eval('.ftc', (e) => Number(e.getAttribute('data-live-frames')));
  await page.getByRole('button', { name: 'Break plant 1 now' }).click();
  await until(6);
  await page.getByRole('button', { name: 'Repair' }).click();
  await until(8.5);
  await page.getByRole('button', { name: 'Pause' }).click();
  await page.waitForTimeout(300);
  const tPaused = await liveT();
  await page.waitForTimeout(300);
  assert.equal(await liveT(), tPaused, 'paused: the clock stands');
  assert.match(await page.textContent('.ftc-live-readout'), /broken at [\d.]+ s, repaired at [\d.]+ s/);
  assert.ok(await page.$eval('.ftc', (e) => Number(e.getAttribute('data-live-frames'))) > f0, 'frames kept coming');
  const live = await csvOf(page);
  // Stop: the run becomes a scenario with the actions' times, simulated as a batch.
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await page.getByRole('button', { name: 'Stop' }).click();
  await framesAtLeast(page, '.ftc', n + 1);
  await page.waitForFunction(() => document.querySelector('.ftc').getAttribute('data-busy') === '0');
  const tf = Number(await page.getByLabel('Fault time', { exact: true }).inputValue());
  const tr = Number(await page.getByLabel('Repair time', { exact: true }).inputValue());
  const tEnd = Number(await page.getByLabel('Horizon', { exact: true }).inputValue());
  assert.ok(tf > 2.9 && tf < tr && tr < tEnd && Math.abs(tEnd - tPaused) < 2e-3, `${tf} ${tr} ${tEnd} ${tPaused}`);
  const hash = await page.evaluate(() => location.hash);
  assert.match(hash, /repair_time=/);
  const batch = await csvOf(page);
  // The link, opened afresh, replays the same traces.
  const { page: p2 } = await open(context, base, '/app/' + hash);
  await framesAtLeast(p2, '.ftc', 1);
  assert.equal(await csvOf(p2), batch, 'the link gives the batch run');
  const rows = (t) => t.trim().split('\n').map((l) => l.split(','));
  const [a, b] = [rows(live), rows(batch)];
  assert.deepEqual(a[0], b[0], 'same columns');
  assert.equal(a.length, b.length, 'same samples');
  for (let j = 1; j < a[0].length; j++) {
    const scale = Math.max(1, ...b.slice(1).map((r) => Math.abs(Number(r[j]))));
    let worst = 0, at = 0;
    for (let i = 1; i < a.length; i++) {
      const d = Math.abs(Number(a[i][j]) - Number(b[i][j]));
      if (d > worst) [worst, at] = [d, i];
    }
    // Where they part, for a failure that happens once in a few runs (12-24).
    assert.ok(worst <= 1e-9 * scale, `${a[0][j]}: live and batch differ by ${worst} at t = ${a[at]?.[0]} (live ${a[at]?.[j]}, batch ${b[at]?.[j]}); fault ${tf}, repair ${tr}, end ${tEnd}, paused at ${tPaused}; rows ${a.length}`);
  }
  assert.deepEqual(problems, []);
  await page.close();
  await p2.close();
});

test('pole-zero maps: a drag and the keyboard move a pole, the field is rewritten in factored form and the plots follow', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await settled(page);
  const g1 = page.getByLabel('G1(s)', { exact: true });
  const settle = () => page.waitForFunction(() => document.querySelector('.ftc').getAttribute('data-busy') === '0', null, { timeout: 20000 });
  const map = page.getByRole('group', { name: 'Pole-zero map of G1' });
  assert.equal(await map.getByRole('button').count(), 3, 'two poles and a zero');
  // Drag the pole at −1 to the left.
  const before = await fingerprint(page, '.ftc');
  const pole = map.getByRole('button', { name: 'pole of G1 at -1' });
  await pole.scrollIntoViewIfNeeded();
  const box = await pole.boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) await page.mouse.move(box.x + box.width / 2 - 3 * i, box.y + box.height / 2);
  await page.mouse.up();
  await settle();
  const dragged = await g1.inputValue();
  const m = dragged.match(/^\(s\+3\)\/\(\(s\+2\)\(s\+([\d.]+)\)\)$/);
  assert.ok(m, `factored, gain kept, the other roots kept: ${dragged}`);
  assert.ok(Number(m[1]) > 1.2, `the pole moved left: ${dragged}`);
  assert.notEqual(await fingerprint(page, '.ftc'), before, 'the plots changed');
  // The keyboard: select the zero and move it right; its name follows.
  const zero = map.getByRole('button', { name: 'zero of G1 at -3' });
  await zero.focus();
  for (let i = 0; i < 5; i++) await page.keyboard.press('ArrowRight');
  await settle();
  const moved = await g1.inputValue();
  assert.match(moved, /^\(s\+2\.\d+\)\//, `the zero moved right: ${moved}`);
  assert.equal(await map.getByRole('button', { name: /^zero of G1 at -2\.\d+$/ }).count(), 1);
  // Into the right half plane: the map warns at once, the panel after the answer.
  const p2 = map.getByRole('button', { name: /^pole of G1 at -2$/ });
  await p2.focus();
  for (let i = 0; i < 6; i++) await page.keyboard.press('Shift+ArrowRight');
  assert.match(await page.textContent('.ftc-pznote'), /G1: a pole in the right half plane/);
  await settle();
  // A double real root splits into a pair when moved off the axis.
  await edit(page, 'G1(s)', '1/(s+1)^2');
  const double = page.getByRole('group', { name: 'Pole-zero map of G1' }).getByRole('button', { name: /^double pole of G1 at -1/ });
  assert.equal(await double.count(), 2);
  await double.first().focus();
  await page.keyboard.press('ArrowUp');
  await settle();
  assert.match(await g1.inputValue(), /^1\/\(\(s\+1\)\^2\+[\d.]+\)$/, 'a complex pair');
  // Brought back to the axis, the pair merges into one double pole again.
  const upper = page.getByRole('group', { name: 'Pole-zero map of G1' }).getByRole('button', { name: /^pole of G1 at -1 \+ [\d.]+j$/ });
  assert.equal(await upper.count(), 1, 'the upper member of the pair');
  await upper.focus();
  await page.keyboard.press('ArrowDown');
  await settle();
  assert.equal(await g1.inputValue(), '1/(s+1)^2', 'merged into a double real pole');
  assert.equal(await page.getByRole('group', { name: 'Pole-zero map of G1' }).getByRole('button', { name: /^double pole of G1 at -1/ }).count(), 2);
  // A field that does not parse refuses a drag: the map says to fix the field first.
  await edit(page, 'G1(s)', '1/(s+1');
  const stale = page.getByRole('group', { name: 'Pole-zero map of G1' }).getByRole('button').first();
  await stale.focus();
  await page.keyboard.press('ArrowLeft');
  assert.match(await page.textContent('.ftc-pznote'), /G1: fix the field first, then drag/);
  assert.equal(await g1.inputValue(), '1/(s+1', 'the text stays as typed, not rewritten from the map');
  // A text changed under a drag (a preset here) ends the drag: its later moves write nothing.
  await edit(page, 'G1(s)', '(s+3)/((s+1.5)(s+2))');
  const p15 = page.getByRole('group', { name: 'Pole-zero map of G1' }).getByRole('button', { name: 'pole of G1 at -1.5' });
  await p15.scrollIntoViewIfNeeded();
  const b15 = await p15.boundingBox();
  const [cx, cy] = [b15.x + b15.width / 2, b15.y + b15.height / 2];
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  for (let i = 1; i <= 3; i++) await page.mouse.move(cx - 3 * i, cy);
  assert.notEqual(await g1.inputValue(), '(s+3)/((s+1.5)(s+2))', 'the drag rewrote the field');
  await page.getByLabel('Preset').selectOption({ index: 1 });
  for (let i = 4; i <= 8; i++) await page.mouse.move(cx - 3 * i, cy);
  await page.mouse.up();
  await settle();
  assert.equal(await g1.inputValue(), '(s+3)/((s+1)(s+2))', "the preset's G1 stays, not the drag's");
  assert.deepEqual(problems, []);
  await page.close();
});

test('the worker draws on the plots\' own canvases (transferred to it); the page reads them as images and exports them as PNG', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await settled(page);
  const seen = await page.$$eval('.ftc-plot canvas', (cs) => Promise.all(cs.map(async (c) => {
    // A canvas whose control went to a worker has no context on the page.
    let page2d;
    try { page2d = c.getContext('2d') ? 'a context' : 'null'; } catch (e) { page2d = e.name; }
    // Its PNG (the export's toDataURL), decoded: the picture's ink.
    const img = new Image();
    img.src = c.toDataURL('image/png');
    await img.decode();
    const k = document.createElement('canvas'); k.width = img.width; k.height = img.height;
    const x = k.getContext('2d'); x.fillStyle = '#fff'; x.fillRect(0, 0, k.width, k.height); x.drawImage(img, 0, 0);
    const d = x.getImageData(0, 0, k.width, k.height).data;
    let png = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] < 250 || d[i + 1] < 250 || d[i + 2] < 250) png++;
    return { page2d, png, size: [img.width, c.width] };
  })));
  assert.equal(seen.length, 6);
  const ink = await inked(page, '.ftc');
  seen.forEach((s, i) => {
    assert.equal(s.page2d, 'InvalidStateError', 'drawn by the worker, not the page');
    assert.equal(s.size[0], s.size[1], 'the PNG at the picture\'s size');
    assert.equal(s.png, ink[i], 'the PNG holds the picture on screen');
    assert.ok(s.png > 2000, `a plot with ink: ${s.png}`);
  });
  const before = await fingerprint(page, '.ftc');
  await edit(page, 'Fault time', '6');
  assert.notEqual(await fingerprint(page, '.ftc'), before, 'an edit changes the pictures');
  assert.deepEqual(problems, []);
  await page.close();
});

test('without transferControlToOffscreen the page draws the worker\'s bitmaps on canvases anyone can read', async () => {
  const { page, problems } = await open(context, base, '/app/', () => { delete HTMLCanvasElement.prototype.transferControlToOffscreen; });
  await settled(page);
  const read = await page.$$eval('.ftc-plot canvas', (cs) => cs.map((c) => {
    const x = c.getContext('2d');
    if (!x) return null;
    const d = x.getImageData(0, 0, c.width, c.height).data;
    let ink = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] < 250 || d[i + 1] < 250 || d[i + 2] < 250) ink++;
    return ink;
  }));
  assert.equal(read.length, 6);
  // The same count as drawing each canvas onto another one (harness.mjs's way).
  assert.deepEqual(read, await inked(page, '.ftc'));
  for (const n of read) assert.ok(n > 2000, `a plot with ink: ${read}`);
  const before = await fingerprint(page, '.ftc');
  await edit(page, 'q(s)', '1/(0.05s+1)');
  assert.notEqual(await fingerprint(page, '.ftc'), before, 'an edit changes the pictures');
  assert.deepEqual(problems, []);
  await page.close();
});

test('a run stopped by the watchdog leaves the last pictures, marked stale; the next worker draws on new canvases', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await settled(page);
  const good = await fingerprint(page, '.ftc');
  await page.$$eval('.ftc-plot canvas', (cs) => cs.forEach((c) => c.setAttribute('data-first', '')));
  // Legitimately slow: issue 10's link (two degree-40 plants at 500,000 samples),
  // with q and Q of degree 20: the engine runs issue 10's alone in 1.5 s, and
  // with Q alone in 1.5-2 s, at the 2 s budget's edge.
  await page.evaluate(() => { location.hash = '#g1=1/(s%2B1)%5E40&plant_g1=1.1/(s%2B1)%5E40&q=1/(0.05s%2B1)%5E20&Q=0.5/(s%2B3)%5E20&t_end=99.9&dt=0.0002'; });
  await page.waitForFunction(() => /took too long/.test(document.querySelector('.ftc-field[data-field=dt] .ftc-msg')?.textContent || ''), null, { timeout: 10000 });
  assert.ok(await page.$eval('.ftc', (e) => e.classList.contains('ftc-stale')), 'marked stale');
  await page.waitForTimeout(300);
  assert.equal(await fingerprint(page, '.ftc'), good, 'the last pictures stay');
  // An error for the next worker: nothing to draw, the old canvases keep showing.
  await edit(page, 'G1(s)', '1/(s+');
  await page.waitForTimeout(300);
  assert.equal(await fingerprint(page, '.ftc'), good, 'the last pictures stay after an error');
  assert.deepEqual(await page.$$eval('.ftc-layers', (ls) => ls.map((l) => [...l.querySelectorAll('canvas')].filter((c) => c.checkVisibility()).map((c) => c.hasAttribute('data-first')).join())),
    Array(6).fill('true'), 'the old canvas is the one in view');
  await edit(page, 'q(s)', '1/(0.1s+1)');
  await edit(page, 'Sample step', '0.01');
  await edit(page, 'G1(s)', '1/(s+1)^40');
  assert.ok(!(await page.$eval('.ftc', (e) => e.classList.contains('ftc-stale'))), 'fresh');
  const after = await page.$$eval('.ftc-layers', (ls) => ls.map((l) => [...l.querySelectorAll('canvas')].map((c) => c.hasAttribute('data-first') ? 'old' : 'new').join()));
  assert.deepEqual(after, Array(6).fill('new'), 'each plot has one canvas, a new one');
  for (const n of await inked(page, '.ftc')) assert.ok(n > 2000, 'drawn by the next worker');
  assert.notEqual(await fingerprint(page, '.ftc'), good, 'the new scenario\'s pictures');
  assert.deepEqual(problems.filter((p) => !/took too long/.test(p)), []);
  await page.close();
});

test('the design table follows each edit in place, and reads as the same scenario opened from a link', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await settled(page);
  const table = await page.evaluateHandle(() => document.querySelector('.ftc-panel table.ftc-blocks'));
  const panel = (pg) => pg.$eval('.ftc-panel', (p) => [...p.querySelectorAll('tr')].map((r) => r.textContent).concat(p.lastElementChild.textContent));
  const before = await panel(page);
  for (const [label, value, key] of [['G1(s)', '(s+5)/((s+1)(s+3))', 'g1'], ['q(s)', '1/(0.05s+1)^2', 'q'], ['G2(s)', '(s+2)/((s+1)(s+4))', 'g2']]) {
    await edit(page, label, value);
    const now = await panel(page);
    assert.notDeepEqual(now, before, `the table changed with ${label}`);
    const { page: p2 } = await open(context, base, '/app/#' + key + '=' + encodeURIComponent(value) + (key !== 'g1' ? '&g1=' + encodeURIComponent('(s+5)/((s+1)(s+3))') : '') + (key === 'g2' ? '&q=' + encodeURIComponent('1/(0.05s+1)^2') : ''));
    await settled(p2);
    assert.deepEqual(now, await panel(p2), `after ${label}: the same table as the link's`);
    await p2.close();
  }
  assert.ok(await table.evaluate((t) => t.isConnected), 'the same table, rewritten in place');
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
    // The page answers: an evaluation round-trips through the main thread. The
    // bounds catch a hang, not a slow machine (speed is the benchmarks' business).
    const elapsed = Date.now() - t0;
    assert.ok(elapsed < 20000, `${hash}: first frame after ${elapsed} ms`);
    const probe = Date.now();
    await page.evaluate(() => 1);
    assert.ok(Date.now() - probe < 3000, `${hash}: the page is responsive`);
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

test("issue 10's links: each answers at once, says what is wrong on its field, and the next edit recovers", async () => {
  const cases = [
    // [fragment, field with the message, message, the edit that recovers]
    ['#g1=1/(s%5E4%2B1)', 'g1', /unstable/, ['G1(s)', '(s+3)/((s+1)(s+2))']],
    ['#r1=step(t-5e6)', null, null, ['r2(t)', 'cos(t)']],
    ['#t_end=4.999999&dt=0.000001', 'dt', /at most 500000/, ['Sample step', '0.001']],
    // Past the command line's limit too: the page's (tighter) budget speaks, and
    // its suggested step fits it (10^9 / 2100 s is 476,191 samples).
    ['#t_end=1e9', 'dt', /the page simulates at most 500000: make the step at least 2100 s/, ['Horizon', '20']],
    ['#g1=(((s%5E40)%5E40)%5E40)', 'g1', /degree/, ['G1(s)', '(s+3)/((s+1)(s+2))']],
    // Slow on purpose, and legitimately: 500,000 samples of a loop with two
    // degree-40 plants and q and Q of degree 20 take seconds (the plants alone,
    // issue 10's link, now take 1.5 s); the watchdog stops it after 2 s and the
    // page says so on the sample step. Two edits recover: a light q, a longer step.
    ['#g1=1/(s%2B1)%5E40&plant_g1=1.1/(s%2B1)%5E40&q=1/(0.05s%2B1)%5E20&Q=0.5/(s%2B3)%5E20&t_end=99.9&dt=0.0002', 'dt', /took too long/, [['q(s)', '1/(0.1s+1)'], ['Sample step', '0.01']]],
  ];
  for (const [hash, field, message, fix] of cases) {
    const { page, problems } = await open(context, base, '/app/' + hash);
    // The main thread answers while the worker computes (a bound that catches a
    // hang, not a slow machine).
    for (let i = 0; i < 3; i++) {
      const t0 = Date.now();
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => r())));
      assert.ok(Date.now() - t0 < 3000, `${hash}: a frame within 3 s`);
    }
    await framesAtLeast(page, '.ftc', 1);
    if (field) {
      const msg = page.locator(`.ftc-field[data-field=${field}] .ftc-msg`);
      assert.match(await msg.textContent(), message, hash);
    }
    const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
    for (const [label, value] of Array.isArray(fix[0]) ? fix : [fix]) await edit(page, label, value);
    await framesAtLeast(page, '.ftc', n + 1);
    if (field) assert.doesNotMatch(await page.locator(`.ftc-field[data-field=${field}] .ftc-msg`).textContent(), message, `${hash}: cleared`);
    assert.ok(!(await page.$eval('.ftc', (e) => e.classList.contains('ftc-stale'))), `${hash}: fresh plots`);
    for (const k of await inked(page, '.ftc')) assert.ok(k > 2000, `${hash}: drawn`);
    assert.deepEqual(problems.filter((p) => !/took too long/.test(p)), [], hash);
    await page.close();
  }
});

test('widgets share one worker, and a removed widget leaves nothing behind', async () => {
  const { page, problems } = await open(context, base, '/site/two-widgets.html');
  for (const id of ['#a', '#b', '#ro', '#bad']) await framesAtLeast(page, id, 1);
  assert.equal(page.workers().length, 1, 'one worker for four widgets');
  const cdp = await page.context().newCDPSession(page);
  const listeners = async (expr) => {
    const { result } = await cdp.send('Runtime.evaluate', { expression: expr });
    return (await cdp.send('DOMDebugger.getEventListeners', { objectId: result.objectId })).listeners.length;
  };
  const before = [await listeners('window'), await listeners('document')];
  const mounted = () => page.evaluate(async () => (await import('/app/ftc-playground.js')).mounted_handles());
  const n0 = await mounted();
  // A widget added and removed again.
  await page.evaluate(() => {
    const w = document.createElement('ftc-playground');
    w.id = 'temp';
    w.setAttribute('plots', 'fig4');
    w.setAttribute('inputs', 'q');
    document.body.append(w);
  });
  await framesAtLeast(page, '#temp', 1);
  assert.equal(await mounted(), n0 + 1);
  const input = await page.evaluateHandle(() => document.querySelector('#temp').shadowRoot.querySelector('input'));
  const layers = await page.evaluateHandle(() => document.querySelector('#temp').shadowRoot.querySelector('.ftc-layers'));
  assert.ok((await input.evaluate((i) => i.isConnected)), 'the widget has its input');
  await page.evaluate(() => document.querySelector('#temp').remove());
  await page.waitForFunction(async () => (await import('/app/ftc-playground.js')).mounted_handles() === 3);
  assert.equal(await mounted(), n0);
  assert.ok(!(await input.evaluate((i) => i.isConnected)), 'its elements, and their listeners, are gone');
  assert.deepEqual([await listeners('window'), await listeners('document')], before, 'no listener on window or document');
  // Nothing keeps the removed widget's elements reachable: its plot's layers,
  // which its pointer and zoom closures hold, are collected once the page drops them.
  await layers.evaluate((l) => { window.__removed = new WeakRef(l); });
  await layers.dispose();
  await input.dispose();
  let collected = false;
  for (let i = 0; i < 20 && !collected; i++) {
    await cdp.send('HeapProfiler.collectGarbage');
    collected = await page.evaluate(() => window.__removed.deref() === undefined);
    if (!collected) await page.waitForTimeout(100);
  }
  assert.ok(collected, "the removed widget's elements are collected");
  // The others still work.
  const a0 = await fingerprint(page, '#a');
  await edit(page, 'q(s)', '1/(0.4s+1)', '#a');
  assert.notEqual(await fingerprint(page, '#a'), a0);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a widget neither restyles its host page nor is restyled by it', async () => {
  // The host's computed styles without the widget, then with it.
  const probe = () => [...document.querySelectorAll('body, h1, #host-h2, #host-label, #host-p')].map((e) => {
    const c = getComputedStyle(e);
    return [c.fontFamily, c.fontSize, c.color, c.textTransform, c.width, c.margin].join('|');
  }).join('\n');
  // The baseline never loaded embed.js nor held the widget: whatever the widget
  // leaves behind in the host shows on one side only.
  const { page: bare } = await open(context, base, '/site/hostile-host-bare.html');
  const { page, problems } = await open(context, base, '/site/hostile-host.html');
  await framesAtLeast(page, '#w', 1);
  const without = await bare.evaluate(probe);
  const withWidget = await page.evaluate(probe);
  assert.equal(withWidget, without, 'the host is styled as without the widget');
  // The widget's label keeps its case and font, its inputs their size, its canvas its width.
  const label = page.locator('#w').getByText('q(s)', { exact: true });
  const st = await label.evaluate((e) => { const c = getComputedStyle(e); return { t: c.textTransform, f: c.fontFamily, w: c.fontWeight, s: c.fontSize, l: c.letterSpacing }; });
  assert.equal(st.t, 'none');
  assert.doesNotMatch(st.f, /Georgia/);
  assert.equal(st.s, '15px');
  assert.equal(st.l, 'normal');
  const inputSize = await page.locator('#w').getByLabel('q(s)', { exact: true }).evaluate((e) => getComputedStyle(e).fontSize);
  assert.equal(inputSize, '14px');
  const cw = await page.$eval('#w', (e) => e.shadowRoot.querySelector('canvas').getBoundingClientRect().width);
  assert.ok(cw > 300, `canvas width ${cw}`);
  assert.equal(await page.locator('#w').getByLabel('q(s)', { exact: true }).count(), 1, 'accessible names reach into the widget');
  // Enter in a field (a form of its own) commits the edit and submits nothing:
  // this host has no form-action policy that would stop a submit.
  const q = page.locator('#w').getByLabel('q(s)', { exact: true });
  const n = Number(await page.$eval('#w', (e) => e.getAttribute('data-frames')));
  await page.evaluate(() => { window.__stayed = true; });
  await q.fill('1/(0.02s+1)');
  await q.press('Enter');
  await framesAtLeast(page, '#w', n + 1);
  assert.equal(await page.evaluate(() => window.__stayed), true, 'Enter did not reload the host');
  assert.deepEqual(problems, []);
  await bare.close();
  await page.close();
});

test('the page as `bash .ci/x serve` serves it (trunk serve) loads with no console error', { timeout: 240000 }, async () => {
  const { spawn } = await import('node:child_process');
  const path = await import('node:path');
  const root = path.resolve(path.dirname(new URL(import.meta.url).pathname), '../..');
  const port = 18000 + Math.floor(Math.random() * 1000);
  const serve = spawn('trunk', ['serve', '--release', '--port', String(port), '--dist', 'target/serve-dist'], { cwd: root, stdio: ['ignore', 'pipe', 'pipe'], detached: true });
  let log = '';
  serve.stdout.on('data', (d) => { log += d; });
  serve.stderr.on('data', (d) => { log += d; });
  try {
    const url = `http://127.0.0.1:${port}/`;
    const deadline = Date.now() + 200000;
    for (;;) {
      try { const r = await fetch(url); if (r.ok && (await r.text()).includes('main.js')) break; } catch {}
      if (Date.now() > deadline || serve.exitCode !== null) throw new Error('trunk serve did not come up:\n' + log);
      await new Promise((r) => setTimeout(r, 500));
    }
    const page = await context.newPage();
    const problems = [];
    page.on('console', (m) => { if (m.type() === 'error' || /Content Security Policy|Refused/.test(m.text())) problems.push(m.text()); });
    page.on('pageerror', (e) => problems.push(e.message));
    await page.goto(url);
    await framesAtLeast(page, '.ftc', 1);
    for (const n of await inked(page, '.ftc')) assert.ok(n > 2000);
    assert.deepEqual(problems, []);
    await page.close();
  } finally {
    try { process.kill(-serve.pid, 'SIGTERM'); } catch {}
  }
});

test('on a 390-px phone the page fits its width', async () => {
  const page = await context.newPage();
  await page.setViewportSize({ width: 390, height: 844 });
  await page.goto(base + '/app/');
  await framesAtLeast(page, '.ftc', 1);
  const w = await page.evaluate(() => document.documentElement.scrollWidth);
  assert.ok(w <= 390, `the page is ${w} px wide`);
  await page.close();
});

test('each committed edit is one history entry, and Back after the first edit returns to the link', async () => {
  const { page, problems } = await open(context, base, '/app/#fault_time=7.5');
  await settled(page);
  const length0 = await page.evaluate(() => history.length);
  const values = ['1/(0.3s+1)', '1/(0.2s+1)', '1/(0.1s+1)'];
  for (const v of values) {
    const q = page.getByLabel('q(s)', { exact: true });
    await q.fill(v);
    await q.press('Tab');
    await page.waitForFunction(() => document.querySelector('.ftc').getAttribute('data-busy') === '0');
  }
  assert.equal(await page.evaluate(() => history.length), length0 + values.length, 'one entry per committed edit');
  for (const want of ['1/(0.2s+1)', '1/(0.3s+1)', '1/(0.01s+1)']) {
    await page.goBack();
    await page.waitForFunction((w) => document.querySelector('#ftc0-q')?.value === w, want, { timeout: 5000 }).catch(async () => {
      assert.fail(`after Back want q ${want}, have ${await page.evaluate(() => [location.hash, document.querySelector('#ftc0-q').value, history.length])}`);
    });
  }
  assert.match(await page.evaluate(() => location.hash), /fault_time=7\.5/, 'Back ends on the link the page was opened with');
  assert.deepEqual(problems, []);
  await page.close();
});

test('an edit committed while typing goes on at once is its own Back step', async () => {
  // A long run (200,001 samples), so its answer comes after the next edit began.
  const { page, problems } = await open(context, base, '/app/#fault_time=7.5&t_end=200');
  await settled(page);
  const length0 = await page.evaluate(() => history.length);
  const q = page.getByLabel('q(s)', { exact: true });
  const tf = page.getByLabel('Fault time', { exact: true });
  await q.fill('1/(0.2s+1)');
  await q.press('Tab');
  await tf.fill('12');
  await tf.press('Tab');
  await page.waitForFunction(() => document.querySelector('.ftc').getAttribute('data-busy') === '0');
  await page.waitForTimeout(400);
  assert.equal(await page.evaluate(() => history.length), length0 + 2, 'one entry per committed edit');
  for (const [wq, wt] of [['1/(0.2s+1)', '7.5'], ['1/(0.01s+1)', '7.5']]) {
    await page.goBack();
    await page.waitForFunction(([wq, wt]) => document.querySelector('#ftc0-q')?.value === wq && document.querySelector('#ftc0-fault_time')?.value === wt, [wq, wt], { timeout: 5000 }).catch(async () => {
      assert.fail(`after Back want q ${wq}, fault time ${wt}; have ${await page.evaluate(() => [location.hash, document.querySelector('#ftc0-q').value, document.querySelector('#ftc0-fault_time')?.value, history.length])}`);
    });
  }
  assert.deepEqual(problems, []);
  await page.close();
});

test('a widget waiting behind another in the shared worker is not blamed for its time', async () => {
  const { page, problems } = await open(context, base, '/site/two-widgets.html');
  for (const id of ['#a', '#b']) await framesAtLeast(page, id, 1);
  const heavy = (id, tEnd) => page.evaluate(([id, tEnd]) => {
    const w = document.createElement('ftc-playground');
    w.id = id;
    // Degree-40 plants and a degree-20 Q: at the page's 500,000 samples, well past
    // the calibration's 1.0-1.6 s (the plants alone took 0.9 s there, 12-24).
    for (const [k, v] of Object.entries({ g1: '1/(s+1)^40', 'plant-g1': '1.1/(s+1)^40', 'estimator-q': '0.5/(s+3)^20', 't-end': String(tEnd), dt: '0.0002', plots: 'fig4', inputs: 'dt' })) w.setAttribute(k, v);
    document.body.prepend(w);
  }, [id, tEnd]);
  const message = (id) => page.locator(id).locator('.ftc-field[data-field=dt] .ftc-msg').textContent();
  // Calibrate on this machine: a horizon for which one heavy widget alone takes
  // 1.0–1.6 s of the worker's time, so two of them together are well over the 2 s budget.
  let tEnd = 12;
  let alone = Infinity;
  for (let i = 0; i < 6; i++) {
    const t0 = Date.now();
    await heavy('cal' + i, tEnd);
    await page.waitForFunction((s) => Number(document.querySelector(s)?.getAttribute('data-frames')) >= 1, '#cal' + i, { timeout: 30000 });
    const took = Date.now() - t0;
    await settled(page, '#cal' + i, 30000);
    alone = /took too long/.test(await message('#cal' + i)) ? Infinity : took;
    await page.evaluate((s) => document.querySelector(s).remove(), '#cal' + i);
    if (alone >= 1000 && alone <= 1600) break;
    // Up to the page's sample budget (500,000 samples: t_end 99 at this dt).
    tEnd = Math.min(99, tEnd * (Number.isFinite(alone) ? 1300 / alone : 0.3));
  }
  assert.ok(alone < 1900, `a heavy widget alone takes ${alone} ms at t_end = ${tEnd}`);
  // Two together then pass the 2 s budget: the second does wait behind the first.
  assert.ok(alone >= 1000, `a heavy widget alone takes only ${alone} ms at t_end = ${tEnd}: the test would not reach the watchdog`);
  await heavy('h1', tEnd);
  await heavy('h2', tEnd);
  for (const id of ['#h1', '#h2']) await settled(page, id, 30000);
  const both = await Promise.all(['#h1', '#h2'].map(message));
  assert.ok(both.filter((m) => /took too long/.test(m)).length === 0, `neither is blamed (each alone: ${alone} ms): ${both}`);
  for (const id of ['#h1', '#h2']) {
    assert.ok(!(await page.$eval(id, (e) => e.shadowRoot.querySelector('.ftc').classList.contains('ftc-stale'))), `${id} drew`);
  }
  assert.deepEqual(problems, []);
  await page.close();
});

test("a mounted widget follows changes of its scenario attributes", async () => {
  const { page, problems } = await open(context, base, '/site/two-widgets.html');
  await framesAtLeast(page, '#a', 1);
  await page.waitForFunction(() => document.querySelector('#a').getAttribute('data-busy') === '0');
  const a0 = await fingerprint(page, '#a');
  const n = Number(await page.$eval('#a', (e) => e.getAttribute('data-frames')));
  await page.evaluate(() => document.querySelector('#a').setAttribute('q', '1/(0.5s+1)'));
  await framesAtLeast(page, '#a', n + 1);
  await page.waitForFunction(() => document.querySelector('#a').getAttribute('data-busy') === '0');
  assert.equal(await page.locator('#a').getByLabel('q(s)', { exact: true }).inputValue(), '1/(0.5s+1)');
  assert.notEqual(await fingerprint(page, '#a'), a0);
  assert.deepEqual(problems, []);
  await page.close();
});

test('beyond the ideal loop: a link opens its section, the trigger and the limit show in the metrics, a bad condition is marked on its field', async () => {
  const { page, problems } = await open(context, base, '/app/#u2_limit=3&fault_when=y%20%3E%200.9&repair_time=15');
  await framesAtLeast(page, '.ftc', 1);
  assert.equal(await page.$eval('.ftc-advanced[data-section=beyond]', (d) => d.open), true, 'the section opens');
  assert.equal(await page.$eval('.ftc-advanced[data-section=mismatch]', (d) => d.open), false);
  const metrics = await page.textContent('.ftc-metrics');
  assert.match(metrics, /fault triggered att = 1\.1957 s/);
  assert.match(metrics, /time with u2 at its limit/);
  // The fault kinds are in the fault-mode menu; choosing one redraws.
  const before = await fingerprint(page, '.ftc');
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await page.getByLabel('Fault mode', { exact: true }).selectOption('stuck');
  await framesAtLeast(page, '.ftc', n + 1);
  await page.waitForFunction(() => document.querySelector('.ftc')?.getAttribute('data-busy') === '0');
  assert.notEqual(await fingerprint(page, '.ftc'), before);
  // A condition that names no signal: the message names the field and marks the word.
  await edit(page, 'Fault when', 'yy > 0.9');
  const msg = page.locator('.ftc-field[data-field=fault_when] .ftc-msg');
  assert.match(await msg.textContent(), /'yy' is not a signal a condition can watch/);
  assert.equal(await msg.locator('mark').textContent(), 'yy');
  await edit(page, 'Fault when', 'y > 0.9');
  assert.equal(await msg.textContent(), '');
  await page.waitForTimeout(400);
  assert.match(decodeURIComponent(new URL(page.url()).hash), /fault_mode=stuck/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('the page exports the scenario as a python-control and a MATLAB script', async () => {
  const { page, problems } = await open(context, base, '/app/#q=1/(0.05s%2B1)&fault_time=7');
  await framesAtLeast(page, '.ftc', 1);
  const fs = await import('node:fs');
  for (const [button, name, needles] of [
    ['Export python-control script', 'ftc_loop.py', ['ct.interconnect', 'ct.forced_response', 'T_F, T_R, T_END, DT = 7.0, np.inf, 20.0, 0.001', 'q = ct.tf([20.0], [1.0, 20.0])']],
    ['Export MATLAB script', 'ftc_loop_script.m', ['connect(', 'lsim(', 'T_F = 7.0;']],
  ]) {
    const [download] = await Promise.all([page.waitForEvent('download'), page.getByRole('button', { name: button }).click()]);
    assert.equal(download.suggestedFilename(), name);
    const text = fs.readFileSync(await download.path(), 'utf8');
    for (const n of needles) assert.ok(text.includes(n), `${name} holds ${n}`);
  }
  // A scenario beyond the exported loop says which field stops the export.
  await page.locator('.ftc-advanced[data-section=beyond] summary').click();
  await edit(page, 'u2 limit', '5');
  await page.getByRole('button', { name: 'Export python-control script' }).click();
  // Beside the buttons, by the field's label, with what to do.
  await page.waitForFunction(() => /No script: u2 limit: .*empty u2 limit to export/.test(document.querySelector('.ftc-toolbar .ftc-export-note')?.textContent || ''));
  assert.deepEqual(problems, []);
  await page.close();
  // A stuck output with a repair is exported (the script's agreement with the
  // simulator is the cross-check's: tests/peers/test_export.py).
  const { page: p2, problems: pr2 } = await open(context, base, '/app/#fault_mode=stuck&repair_time=12.5');
  await framesAtLeast(p2, '.ftc', 1);
  const [download] = await Promise.all([p2.waitForEvent('download'), p2.getByRole('button', { name: 'Export python-control script' }).click()]);
  const text = fs.readFileSync(await download.path(), 'utf8');
  for (const n of ['T_F, T_R, T_END, DT = 10.0, 12.5, 20.0, 0.001', 'F_LEVEL, F_SLOPE, F_STUCK = 0.0, 0.0, True', 'ACTUATOR, OUTPUT = 1.0, 0.0']) {
    assert.ok(text.includes(n), `the stuck scenario's script holds ${n}`);
  }
  assert.deepEqual(pr2, []);
  await p2.close();
});

test('hovering a time plot reads every curve at the pointer\'s time, the same trace alike on two plots', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await settled(page);
  const read = async (key, share) => {
    const layers = page.locator(`.ftc-plot[data-plot=${key}] .ftc-layers`);
    await layers.scrollIntoViewIfNeeded();
    const box = await layers.boundingBox();
    // The plotting area: 64 CSS px from the left, 18 from the right.
    await page.mouse.move(box.x + 64 + share * (box.width - 82), box.y + box.height / 2);
    const tip = page.locator(`.ftc-plot[data-plot=${key}] .ftc-tip`);
    await tip.waitFor({ state: 'visible' });
    await page.waitForFunction((k) => /^t = /.test(document.querySelector(`.ftc-plot[data-plot=${k}] .ftc-tip`).textContent), key);
    const text = await tip.textContent();
    await page.mouse.move(box.x - 20, box.y - 20);
    await tip.waitFor({ state: 'hidden' });
    return text;
  };
  const fig4 = await read('fig4', 0.75);
  const t = Number(fig4.match(/^t = ([\d.]+) s/)[1]);
  assert.ok(Math.abs(t - 15) < 0.1, `three quarters of 0–20 s: ${fig4}`);
  assert.match(fig4, /\ny: -?[\d.]+/);
  assert.match(fig4, /\nG2u2: -?[\d.]+/);
  const recovery = await read('recovery', 0.75);
  assert.equal(recovery.match(/^t = [\d.]+ s/)[0], fig4.match(/^t = [\d.]+ s/)[0], 'the same sample');
  assert.equal(recovery.match(/y compensated: (-?[\d.]+)/)[1], fig4.match(/\ny: (-?[\d.]+)/)[1], 'y alike on both plots');
  assert.match(recovery, /y nominal: -?[\d.]+/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a time plot zooms and pans (keys, Ctrl + wheel about the pointer, a drag) and a double-click shows the whole run again', async () => {
  const { page, problems } = await open(context, base, '/app/');
  await page.setViewportSize({ width: 1200, height: 900 });
  await settled(page);
  const sel = '.ftc-plot[data-plot=fig4]';
  const layers = page.locator(`${sel} .ftc-layers`);
  await layers.scrollIntoViewIfNeeded();
  // A hash of the plot's pixels, as the page sees them.
  await page.evaluate(() => {
    window.__pixels = (s) => {
      const c = document.querySelector(`${s} .ftc-layers canvas`);
      const k = document.createElement('canvas'); k.width = c.width; k.height = c.height;
      const x = k.getContext('2d'); x.drawImage(c, 0, 0);
      const d = x.getImageData(0, 0, k.width, k.height).data; let h = 0;
      for (let i = 0; i < d.length; i += 16) h = (h * 31 + d[i]) >>> 0;
      return h;
    };
  });
  const pixels = () => page.evaluate((s) => window.__pixels(s), sel);
  const redrawn = async (old) => page.waitForFunction(([s, o]) =>
    window.__pixels(s) !== o && document.querySelector('.ftc').getAttribute('data-busy') === '0', [sel, old], { polling: 'raf' });
  // The time under the pointer at a share of the plotting area (64 px from the left, 18 from the right).
  let box = await layers.boundingBox();
  const at = (share) => box.x + 64 + share * (box.width - 82);
  const timeAt = async (share, s = sel) => {
    const b = s === sel ? box : await page.locator(`${s} .ftc-layers`).boundingBox();
    await page.mouse.move(b.x + 64 + share * (b.width - 82), b.y + b.height / 2);
    await page.waitForFunction((q) => /^t = /.test(document.querySelector(`${q} .ftc-tip`)?.textContent || ''), s);
    // The readout answers the last position asked: wait for it to settle.
    let text = '';
    for (let i = 0; i < 20; i++) {
      await page.waitForTimeout(50);
      const now = await page.textContent(`${s} .ftc-tip`);
      if (now === text) break;
      text = now;
    }
    return Number(text.match(/^t = (-?[\d.]+) s/)[1]);
  };
  const whole = await pixels();
  const near = (a, b, tol, what) => assert.ok(Math.abs(a - b) <= tol, `${what}: ${a} against ${b}`);
  near(await timeAt(0.75), 15, 0.05, 'the whole run: three quarters of 0–20 s');
  // Three presses of + with the plot focused: an eighth of the axis about its middle, 8.75–11.25 s.
  await layers.focus();
  for (let i = 0; i < 3; i++) await page.keyboard.press('+');
  await redrawn(whole);
  near(await timeAt(0.75), 8.75 + 0.75 * 2.5, 0.01, 'after three presses of +');
  near(await timeAt(0), 8.75, 0.01, 'the left edge');
  // Ctrl + wheel zooms about the pointer: the time under it stays.
  const t0 = await timeAt(0.3);
  const before = await pixels();
  await page.keyboard.down('Control');
  await page.mouse.wheel(0, -300);
  await page.keyboard.up('Control');
  await redrawn(before);
  near(await timeAt(0.3), t0, 0.002, 'the time under the pointer after Ctrl + wheel');
  const span = (await timeAt(1)) - (await timeAt(0));
  near(span, 2.5 * Math.exp(-0.6), 0.01, 'the view after the wheel');
  // A plain wheel scrolls the page and leaves the zoom.
  const scrolled = await pixels();
  await page.mouse.move(at(0.5), box.y + box.height / 2);
  await page.mouse.wheel(0, 60);
  await page.waitForTimeout(300);
  assert.equal(await pixels(), scrolled, 'a plain wheel does not zoom');
  await layers.scrollIntoViewIfNeeded();
  box = await layers.boundingBox();
  // Zooms are the plot's own: the recovery plot still shows 0–20 s.
  await page.locator('.ftc-plot[data-plot=recovery] .ftc-layers').scrollIntoViewIfNeeded();
  near(await timeAt(0.75, '.ftc-plot[data-plot=recovery]'), 15, 0.05, 'the recovery plot, not zoomed');
  await layers.scrollIntoViewIfNeeded();
  box = await layers.boundingBox();
  // A drag to the left by a quarter of the plotting area shows later times.
  const t5 = await timeAt(0.5);
  await page.mouse.move(at(0.5), box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(at(0.25), box.y + box.height / 2, { steps: 5 });
  await page.mouse.up();
  await redrawn(scrolled);
  near(await timeAt(0.5), t5 + span / 4, 0.01, 'after a drag of a quarter');
  // A double-click shows the whole run, the same pixels as before the zoom.
  await page.mouse.dblclick(at(0.5), box.y + box.height / 2);
  await page.waitForFunction(([s, o]) => window.__pixels(s) === o, [sel, whole], { polling: 'raf', timeout: 5000 });
  near(await timeAt(0.75), 15, 0.05, 'the whole run again');
  assert.deepEqual(problems, []);
  await page.close();
});

test('the frequency view finds the peak of a lightly damped G1 to 1 %', async () => {
  const { page, problems } = await open(context, base, '/app/#g1=1/(s%5E2%2B0.01s%2B1)');
  await framesAtLeast(page, '.ftc', 1);
  assert.equal(await page.locator('.ftc-plot[data-plot=bode] .ftc-layers[role=img]').count(), 1);
  const text = await page.textContent('.ftc-metrics');
  const m = text.match(/peak \|G1\| ([0-9.]+) at ω = ([0-9.]+) rad\/s/);
  assert.ok(m, text);
  // 1/(2ζ√(1−ζ²)) with ζ = 0.005, at ω = √(1 − 2ζ²).
  const truePeak = 1 / (2 * 0.005 * Math.sqrt(1 - 0.005 ** 2));
  assert.ok(Math.abs(Number(m[1]) / truePeak - 1) < 0.01, `peak ${m[1]} vs ${truePeak}`);
  assert.ok(Math.abs(Number(m[2]) - 1) < 0.01, `at ${m[2]}`);
  for (const n of await inked(page, '.ftc-plot[data-plot=bode]')) assert.ok(n > 2000);
  // Hovering reads the values at the pointer's frequency; at the plot's middle,
  // a decade-spanning log axis puts ω between its ends.
  const layers = page.locator('.ftc-plot[data-plot=bode] .ftc-layers');
  await layers.scrollIntoViewIfNeeded();
  const box = await layers.boundingBox();
  await page.mouse.move(box.x + 64 + (box.width - 72) / 2, box.y + box.height / 3);
  const tip = page.locator('.ftc-plot[data-plot=bode] .ftc-tip');
  await tip.waitFor({ state: 'visible' });
  const tipText = await tip.textContent();
  // The view spans 0.1 to 1000 rad/s here: its middle is 10.
  assert.match(tipText, /ω = 10\.0000 rad\/s/);
  assert.match(tipText, /G1: -?[0-9.]+ dB, -?[0-9.]+°/);
  assert.match(tipText, /1 − q\(1\+Q\):/);
  await page.mouse.move(box.x - 20, box.y - 20);
  await tip.waitFor({ state: 'hidden' });
  assert.deepEqual(problems, []);
  await page.close();
});

test('the sweep view maps a metric over two axes in a pool of workers; a click opens the point, whose run reads the same value; the link carries the sweep', { timeout: 120000 }, async () => {
  // The issue's sweep: the real plant 1's gain k against q's time constant tau.
  const link = '/app/#params=' + encodeURIComponent('k=1, tau=0.01') + '&plant_g1=' + encodeURIComponent('k*(s+3)/((s+1)(s+2))') + '&q=' + encodeURIComponent('1/(tau s+1)');
  const { page, problems } = await open(context, base, link);
  await framesAtLeast(page, '.ftc', 1);
  await page.locator('.ftc-sweep > summary').click();
  // A bad axis is an error on its field, naming what may be swept.
  await page.getByLabel('First axis').fill('kk=1:2:3');
  await page.getByRole('button', { name: 'Run sweep' }).click();
  const xmsg = page.locator('.ftc-sweep .ftc-field[data-field=sweep_x] .ftc-msg');
  await page.waitForFunction(() => document.querySelector('.ftc-sweep .ftc-field[data-field=sweep_x] .ftc-msg')?.textContent !== '');
  assert.match(await xmsg.textContent(), /'kk' is neither a parameter nor a numeric field: the parameters are k, tau/);
  // One axis that is also a metric's name draws as lines.
  await page.getByLabel('First axis').fill('fault_time=2:18:5');
  await page.getByRole('button', { name: 'Run sweep' }).click();
  await page.waitForFunction(() => document.querySelector('.ftc-sweep')?.getAttribute('data-sweep-drawn') === '5', null, { timeout: 60000 });
  assert.equal(await page.textContent('.ftc-sweep-readout'), '');
  await page.getByLabel('First axis').fill('k=0.5:1.5:41');
  await page.getByLabel('Second axis (optional)').fill('tau=1e-3:1e-1:25:log');
  await page.locator('.ftc-sweep select').selectOption('max_error');
  await page.getByRole('button', { name: 'Run sweep' }).click();
  await page.waitForFunction(() => document.querySelector('.ftc-sweep')?.getAttribute('data-sweep-done') === '1', null, { timeout: 90000 });
  assert.equal(await xmsg.textContent(), '');
  const status = await page.textContent('.ftc-sweep-status');
  console.log(`# sweep view: ${status}`);
  assert.match(status, /^1025 points in [\d.]+ s on \d workers?\.$/);
  await page.waitForFunction(() => {
    const c = document.querySelector('.ftc-sweep canvas');
    return c && c.getAttribute('data-frame') && document.querySelector('.ftc-sweep')?.getAttribute('data-sweep-drawn') === '1025';
  });
  // Every cell coloured: sample the canvas's pixels inside the plotting area.
  const grey = await page.evaluate(() => {
    const c = document.querySelector('.ftc-sweep canvas');
    const [l, t, r, b] = c.getAttribute('data-frame').split(' ').map(Number);
    const d = c.getContext('2d').getImageData(l + 2, t + 2, r - l - 4, b - t - 4).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] === 200 && d[i + 1] === 200 && d[i + 2] === 200) n++;
    return n;
  });
  assert.equal(grey, 0, 'no grey (missing) cell');
  // Click the cell of k = 1.2, tau = 0.01: on the heatmap's axes, which reach half a
  // cell past the first and last values (in decades for tau).
  const fx = (1.2 - (0.5 - 0.0125)) / (1.0 + 0.025);
  const fy = (-2 - (-3 - 1 / 24)) / (2 + 2 / 24);
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await page.evaluate(([fx, fy]) => {
    const c = document.querySelector('.ftc-sweep canvas');
    const [l, t, r, b] = c.getAttribute('data-frame').split(' ').map(Number);
    const rect = c.getBoundingClientRect();
    const s = rect.width / c.width;
    const x = rect.left + (l + fx * (r - l)) * s, y = rect.top + (b - fy * (b - t)) * s;
    c.dispatchEvent(new MouseEvent('click', { clientX: x, clientY: y, bubbles: true }));
  }, [fx, fy]);
  await framesAtLeast(page, '.ftc', n + 1);
  await settled(page);
  const readout = await page.textContent('.ftc-sweep-readout');
  const m = readout.match(/^Opened k = 1\.2000, tau = 0\.0100: max_error = ([\d.e-]+)$/);
  assert.ok(m, readout);
  assert.equal(await page.getByLabel('Parameters', { exact: true }).inputValue(), 'k=1.2, tau=0.01');
  // The point's value is the single run's, as the metrics panel shows it.
  // (the samples' own maximum follows in parentheses where it is lower: issue 22, item 2)
  assert.match(await page.textContent('.ftc-metrics'), new RegExp(`after the fault${m[1].replace('.', '\\.')}( \\([^)]*at the samples\\))? compensated`));
  // The link carries the sweep, and a fresh page with it runs the sweep again.
  const hash = await page.evaluate(() => location.hash);
  assert.match(hash, /sweep_x=k%3D0\.5%3A1\.5%3A41&sweep_y=tau%3D1e-3%3A1e-1%3A25%3Alog&sweep_metric=max_error/);
  const { page: p2, problems: q2 } = await open(context, base, '/app/' + hash);
  await p2.waitForFunction(() => document.querySelector('.ftc-sweep')?.getAttribute('data-sweep-done') === '1', null, { timeout: 90000 });
  assert.equal(await p2.getByLabel('Second axis (optional)').inputValue(), 'tau=1e-3:1e-1:25:log');
  assert.ok(await p2.$eval('.ftc-sweep', (e) => e.open));
  assert.deepEqual(q2, []);
  await p2.close();
  assert.deepEqual(problems, []);
  await page.close();
});

// The page's cost per edit in headless Chromium (README, "Performance"), measured
// from outside the page and printed beside the page's own figures:
// - main-thread busy per edit: Chromium's own Performance metrics (CDP TaskDuration
//   before and after each edit), less the cost of the probe itself (idle frames);
//   beside it the main thread's CPU time in the same window (ThreadTime): on a
//   machine with few cores the gap is time the main thread waited for a core in
//   its tasks (the worker, the compositor and the test driver run meanwhile);
// - input to changed pixels: a canvas the edit changes, polled every animation frame;
// - the worker's time per request and the page's own main-thread time (data-* figures).
// Edits: the fault time (40 values), q(s) (30), G1(s) (20), on the paper's example,
// at 1400 × 1000, as ../shared/bench/edit_cost.mjs does.
import { serve, launch, framesAtLeast, openForEdits, EDITS } from './harness.mjs';

const { server, base } = await serve();
const context = await launch();
const { page, cdp } = await openForEdits(context, base);
await cdp.send('Performance.enable');
// [wall, cpu] ms so far: TaskDuration and ThreadTime.
const metrics = async () => { const m = (await cdp.send('Performance.getMetrics')).metrics; return ['TaskDuration', 'ThreadTime'].map((n) => 1000 * m.find((x) => x.name === n).value); };
const busy = async () => (await metrics())[0];
const frames = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(() => r()))));
const med = (a) => { const b = [...a].sort((x, y) => x - y); return b.length ? b[Math.floor(b.length / 2)] : null; };
const own = (name) => page.$eval('.ftc', (e, n) => Number(e.getAttribute(n)), name);

// Arms a poll of the recovery plot (the fourth canvas): resolves with the time to its first change.
const armLatency = () => page.evaluate(() => {
  const ls = [...document.querySelectorAll('.ftc-layers')];
  const cs = [...ls[Math.min(3, ls.length - 1)].querySelectorAll('canvas')];
  const k = document.createElement('canvas'); const x = k.getContext('2d', { willReadFrequently: true });
  const sig = () => { k.width = cs[0].width; k.height = cs[0].height; for (const c of cs) x.drawImage(c, 0, 0); const d = x.getImageData(0, 0, k.width, k.height).data; let h = 0; for (let i = 0; i < d.length; i += 16) h = (h * 31 + d[i] + d[i + 1] * 7 + d[i + 2] * 13) % 1000000007; return h; };
  const before = sig();
  window.__lat = new Promise((resolve) => {
    const t0 = performance.now(); let n = 0;
    const tick = () => { if (sig() !== before) resolve(performance.now() - t0); else if (++n > 120) resolve(null); else requestAnimationFrame(tick); };
    requestAnimationFrame(tick);
  });
});

const idle = [], idleCpu = [];
for (let i = 0; i < 20; i++) {
  await frames(); const [b0, c0] = await metrics(); await frames(); await frames(); const [b1, c1] = await metrics();
  idle.push(b1 - b0); idleCpu.push(c1 - c0);
}
const probe = med(idle), probeCpu = med(idleCpu);

async function measure(label, values, locator) {
  const per = [], perCpu = [], lat = [], worker = [], sim = [], page_ms = [];
  for (let i = 0; i < values.length; i++) {
    // The text is selected outside the measured window, then replaced as one
    // keyboard insertion (CDP Input.insertText: one input event, as a paste or an
    // IME commit): the window holds the page's work, not Playwright's locator.
    await locator.evaluate((e) => { e.focus(); e.select(); });
    await frames();
    const [b0, c0] = await metrics();
    await cdp.send('Input.insertText', { text: values[i] });
    await frames(); await frames();
    const [b1, c1] = await metrics();
    if (i >= 3) { per.push(b1 - b0 - probe); perCpu.push(c1 - c0 - probeCpu); worker.push(await own('data-worker-ms')); sim.push(await own('data-simulate-ms')); page_ms.push(await own('data-frame-ms')); }
  }
  for (let i = 0; i < values.length; i++) {
    await frames();
    await locator.evaluate((e) => { e.focus(); e.select(); });
    await armLatency();
    await cdp.send('Input.insertText', { text: values[(i + 1) % values.length] });
    const l = await page.evaluate(() => window.__lat);
    if (i >= 3 && l !== null) lat.push(l);
  }
  const row = {
    edit: label,
    main_thread_ms_median_browser: +med(per).toFixed(2),
    main_thread_ms_max_browser: +Math.max(...per).toFixed(2),
    main_thread_cpu_ms_median_browser: +med(perCpu).toFixed(2),
    input_to_changed_pixels_ms_median: lat.length ? +med(lat).toFixed(1) : null,
    worker_ms_median_page: +med(worker).toFixed(2),
    worker_simulate_ms_median_page: +med(sim).toFixed(2),
    main_thread_ms_median_page: +med(page_ms).toFixed(2),
  };
  console.log(JSON.stringify(row));
  return row;
}

console.log(JSON.stringify({ probe_cost_ms: +probe.toFixed(2), probe_cpu_ms: +probeCpu.toFixed(2) }));
for (const [key, n] of [['fault', 40], ['q', 30], ['g1', 20]]) {
  const e = EDITS[key];
  await measure(e.name, Array.from({ length: n }, (_, i) => e.value(i)), page.getByLabel(e.label, { exact: true }));
}

// The floor: the same insertion into a bare text input added to the same page
// (no listener of ours): what typing costs Chromium on this page and machine.
{
  await page.evaluate(() => { const i = document.createElement('input'); i.id = 'bench-floor'; i.style.cssText = 'position:fixed;top:0;left:0;width:200px'; document.body.append(i); });
  const per = [];
  const floor = page.locator('#bench-floor');
  for (let i = 0; i < 30; i++) {
    await floor.evaluate((e) => { e.focus(); e.select(); });
    await frames();
    const b0 = await busy();
    await cdp.send('Input.insertText', { text: `1/(${(0.005 + i * 0.002).toFixed(3)}s+1)` });
    await frames(); await frames();
    if (i >= 3) per.push((await busy()) - b0 - probe);
  }
  await floor.evaluate((e) => e.remove());
  console.log(JSON.stringify({ edit: 'a bare input on the same page (the floor)', main_thread_ms_median_browser: +med(per).toFixed(2) }));
}

// The outside measurement's floor: Playwright's fill (edit_cost.mjs's edit) into a
// clone of the fault-time input, which has the same label, place and styles but no
// listener of ours.
{
  await page.evaluate(() => { const i = document.querySelector('.ftc-field[data-field=fault_time] input'); i.replaceWith(i.cloneNode(true)); });
  const loc = page.getByLabel('Fault time', { exact: true }).first();
  const per = [], perCpu = [];
  for (let i = 0; i < 40; i++) {
    await frames();
    const [b0, c0] = await metrics();
    await loc.fill(EDITS.fault.value(i));
    await frames(); await frames();
    const [b1, c1] = await metrics();
    if (i >= 3) { per.push(b1 - b0 - probe); perCpu.push(c1 - c0 - probeCpu); }
  }
  console.log(JSON.stringify({ edit: "fill into the fault time's input without our listener (the outside floor)", main_thread_ms_median_browser: +med(per).toFixed(2), main_thread_cpu_ms_median_browser: +med(perCpu).toFixed(2) }));
}

// A drag of the fault time: the slider moves once per animation frame for 2 s
// (input events, as a pointer drag sends); each frame, is Figure 4 new?
{
  await page.goto(base + '/app/');
  await framesAtLeast(page, '.ftc', 1);
  await page.waitForTimeout(500);
  const r = await page.evaluate(() => new Promise((done) => {
    const s = document.querySelector('.ftc-slider');
    const c = document.querySelector('.ftc-plot[data-plot="fig4"] canvas');
    const k = document.createElement('canvas'); const x = k.getContext('2d', { willReadFrequently: true });
    const sig = () => { k.width = c.width; k.height = c.height; x.drawImage(c, 0, 0); const d = x.getImageData(0, 0, k.width, k.height).data; let h = 0; for (let i = 0; i < d.length; i += 8) h = (h * 31 + d[i] + d[i + 2] * 7) % 1000000007; return h; };
    let n = 0, fresh = 0, last = sig(); const t0 = performance.now();
    const tick = () => {
      const now = sig(); if (n > 0 && now !== last) fresh++; last = now;
      if (performance.now() - t0 > 2000) { done({ frames: n, frames_with_a_new_figure_4: fresh }); return; }
      s.value = String(2 + 6 * ((n * 0.01) % 1)); s.dispatchEvent(new Event('input', { bubbles: true })); n++;
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }));
  console.log(JSON.stringify({ drag: 'fault time, one step per animation frame, 2 s', ...r }));
}

// Live mode (issue 9): the paper's example at ×1 for 10 s of the page's clock.
// Each animation frame asks the worker for the samples up to the clock's time
// unless the previous frame is still being drawn: that frame is missed.
{
  await page.goto(base + '/app/');
  await framesAtLeast(page, '.ftc', 1);
  await page.getByRole('button', { name: 'Live' }).click();
  await page.waitForFunction(() => document.querySelector('.ftc').hasAttribute('data-live-frames'));
  const read = () => page.$eval('.ftc', (e) => [Number(e.getAttribute('data-live-frames')), Number(e.getAttribute('data-live-missed') || 0)]);
  const rafs = await page.evaluate(() => new Promise((r) => { let n = 0; const t0 = performance.now(); const f = () => { n++; if (performance.now() - t0 < 10000) requestAnimationFrame(f); else r(n); }; requestAnimationFrame(f); }).then(async (n) => n));
  const [frames, missed] = await read();
  const work = [];
  for (let i = 0; i < 30; i++) { await page.waitForTimeout(30); work.push(await page.$eval('.ftc', (e) => Number(e.getAttribute('data-live-work-ms')))); }
  console.log(JSON.stringify({ live: 'paper example ×1, 10 s', animation_frames: rafs, frames_drawn: frames, frames_missed: missed, worker_ms_per_frame_median: +med(work).toFixed(2) }));
}
await context.close();
server.close();

// Edit-to-pixels benchmark in headless Chromium (README, "Performance"): drags the
// fault-time slider over 60 positions on the paper's example, then types 30 values
// of q(s), and prints the work per frame (re-simulate and redraw) and the time from
// the input event to finished pixels (which also waits for the next animation frame).
import { serve, launch, open, framesAtLeast } from './harness.mjs';

const { server, base } = await serve();
const context = await launch();
const { page } = await open(context, base, '/app/');
await framesAtLeast(page, '.ftc', 1);
const slider = page.getByLabel('Fault time (slider)');
const work = [];
const total = [];
const sim = [];
const draw = [];
for (let i = 0; i < 60; i++) {
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await slider.fill(String(2 + (i * 16) / 59));
  await framesAtLeast(page, '.ftc', n + 1);
  const [w, t, s, d] = await page.$eval('.ftc', (e) => ['data-frame-ms', 'data-edit-to-pixels-ms', 'data-simulate-ms', 'data-draw-ms'].map((a) => Number(e.getAttribute(a))));
  if (i >= 5) { work.push(w); total.push(t); sim.push(s); draw.push(d); } // the first frames include compilation
}
const med = (a) => [...a].sort((x, y) => x - y)[Math.floor(a.length / 2)];
// Typing into q(s): every plot depends on q, so all five redraw.
const q = page.getByLabel('q(s)', { exact: true });
const full = [];
for (let i = 0; i < 30; i++) {
  const n = Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frames')));
  await q.fill(`1/(${(0.005 + i * 0.002).toFixed(3)}s+1)`);
  await framesAtLeast(page, '.ftc', n + 1);
  if (i >= 3) full.push(Number(await page.$eval('.ftc', (e) => e.getAttribute('data-frame-ms'))));
}
console.log(JSON.stringify({
  typing_q_work_per_frame_median_ms: med(full),
  typing_q_work_per_frame_max_ms: Math.max(...full),
}));
console.log(JSON.stringify({
  frames: work.length,
  work_per_frame_median_ms: med(work),
  work_per_frame_max_ms: Math.max(...work),
  simulate_and_panel_median_ms: med(sim),
  draw_five_plots_median_ms: med(draw),
  edit_to_pixels_median_ms: med(total),
  edit_to_pixels_max_ms: Math.max(...total),
}));
await context.close();
server.close();

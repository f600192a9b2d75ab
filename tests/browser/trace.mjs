// Where the main thread's time goes per edit: a Chromium trace (CDP Tracing,
// devtools.timeline) of N edits of one field, summed by event name on the
// renderer's main thread (self time of top-level tasks' children).
// Usage: node trace.mjs [fault|q|g1] [edits]
import { serve, launch, openForEdits, EDITS } from './harness.mjs';

const which = process.argv[2] || 'fault';
const n = Number(process.argv[3] || 20);
const { server, base } = await serve();
const context = await launch();
const { page, cdp } = await openForEdits(context, base);
const { label, value } = EDITS[which];
const loc = page.getByLabel(label, { exact: true });
const frames = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(() => r()))));
const events = [];
cdp.on('Tracing.dataCollected', (d) => events.push(...d.value));
const done = new Promise((r) => cdp.once('Tracing.tracingComplete', r));
await cdp.send('Tracing.start', { categories: process.env.CATS || 'devtools.timeline,disabled-by-default-devtools.timeline,v8.execute,blink', transferMode: 'ReportEvents' });
for (let i = 0; i < n; i++) {
  await loc.evaluate((e) => { e.focus(); e.select(); });
  await frames();
  await page.evaluate(() => console.timeStamp('edit'));
  await cdp.send('Input.insertText', { text: value(i) });
  await page.waitForFunction(() => document.querySelector('.ftc').getAttribute('data-busy') === '0');
  await frames();
}
await cdp.send('Tracing.end');
await done;
// The renderer main thread.
const names = new Map();
for (const e of events) if (e.name === 'thread_name') names.set(`${e.pid}:${e.tid}`, e.args.name);
const main = [...names].filter(([, v]) => v === 'CrRendererMain').map(([k]) => k);
const tasks = new Map(); let total = 0;
// Complete events ('X') on the main thread, by name, durations (inclusive) in ms.
for (const e of events) {
  const k = `${e.pid}:${e.tid}`;
  if (!main.includes(k) || e.ph !== 'X' || !e.dur) continue;
  const v = tasks.get(e.name) || [0, 0];
  v[0] += e.dur / 1000; v[1]++;
  tasks.set(e.name, v);
  if (e.name === 'RunTask') total += e.dur / 1000;
}
console.log(`${which}: ${n} edits; RunTask total ${(total / n).toFixed(2)} ms per edit`);
for (const [k, [d, c]] of [...tasks].sort((a, b) => b[1][0] - a[1][0]).slice(0, 40)) console.log(`${(d / n).toFixed(2).padStart(8)} ms/edit ${String(c).padStart(6)}  ${k}`);
// One edit laid out: each task on the main thread from its mark to the next, with its biggest parts.
const mk = events.filter((e) => e.name === 'TimeStamp' && main.includes(`${e.pid}:${e.tid}`)).map((e) => e.ts);
const on = events.filter((e) => main.includes(`${e.pid}:${e.tid}`) && e.ph === 'X' && e.dur).sort((a, b) => a.ts - b.ts);
for (const j of [Math.floor(n / 2), Math.floor(n / 2) + 1]) {
  const [a, b] = [mk[j], mk[j + 1] ?? Infinity];
  console.log(`-- edit ${j}`);
  let sum = 0;
  for (const t of on.filter((e) => e.name === 'RunTask' && e.ts >= a && e.ts < b)) {
    sum += t.dur / 1000;
    if (t.dur < 100) continue;
    const kids = on.filter((e) => e !== t && e.ts >= t.ts && e.ts + e.dur <= t.ts + t.dur && e.name !== 'RunTask');
    const top = kids.sort((x, y) => y.dur - x.dur).slice(0, 6).map((e) => `${e.name} ${(e.dur / 1000).toFixed(2)}`);
    console.log(`${((t.ts - a) / 1000).toFixed(1).padStart(7)} ms +${(t.dur / 1000).toFixed(2)}  ${top.join(' | ')}`);
  }
  console.log(`sum ${sum.toFixed(2)} ms`);
  for (const e of events.filter((e) => main.includes(`${e.pid}:${e.tid}`) && e.ts >= a && e.ts < b && ['Layout', 'UpdateLayoutTree', 'Paint', 'PaintImage', 'ScheduleStyleRecalculation', 'InvalidateLayout', 'StyleRecalcInvalidationTracking', 'LayoutInvalidationTracking'].includes(e.name))) {
    console.log(`${((e.ts - a) / 1000).toFixed(1).padStart(7)} ${e.name} ${e.dur ? (e.dur / 1000).toFixed(2) : ''} ${JSON.stringify(e.args).slice(0, 300)}`);
  }
}
await context.close();
server.close();

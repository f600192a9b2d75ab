// What the main thread does inside edit_cost.mjs's window (fill, then two frames),
// on the page or on a trivial page (FLOOR=1): a trace of N fills, each window's
// top-level tasks summed by their largest direct children.
// Usage: node window.mjs [fault|q|g1] [edits]; INVAL=1 adds style and layout
// invalidations by node, CSS='...' adds a style sheet to the page first (to try one).
import { serve, launch, openForEdits, EDITS } from './harness.mjs';

const which = process.argv[2] || 'q';
const n = Number(process.argv[3] || 20);
const { server, base } = await serve();
const context = await launch();
let { page, cdp } = await openForEdits(context, base);
if (process.env.FLOOR) { page = await context.newPage(); await page.setViewportSize({ width: 1400, height: 1000 }); cdp = await context.newCDPSession(page); } 
if (process.env.FLOOR) await page.setContent(`<!doctype html><meta charset=utf-8><body style="font:14px sans-serif">
<label>Fault time <input id=a type=number value=10></label><label>q(s) <input id=b value="1/(0.01s+1)"></label>
<label>G1(s) <input id=c value="(s+3)/((s+1)(s+2))"></label><div>${[0, 1, 2, 3].map(() => "<canvas width=600 height=260></canvas>").join("")}</div>
<script>let k=0;for(const i of document.querySelectorAll("input"))i.addEventListener("input",()=>{k++;for(const c of document.querySelectorAll("canvas")){const x=c.getContext("2d");x.fillStyle="hsl("+(k*37%360)+",60%,60%)";x.fillRect(0,0,c.width,c.height);}});</script>`);
const { label, value } = EDITS[which];
if (process.env.CSS) await page.evaluate((css) => { const st = document.createElement('style'); st.textContent = css; document.head.append(st); }, process.env.CSS);
await page.waitForTimeout(300);
const loc = page.getByLabel(label, { exact: true }).first();
const frames = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(() => r()))));
const events = [];
cdp.on('Tracing.dataCollected', (d) => events.push(...d.value));
const done = new Promise((r) => cdp.once('Tracing.tracingComplete', r));
await cdp.send('Tracing.start', { categories: 'devtools.timeline,disabled-by-default-devtools.timeline,toplevel,blink' + (process.env.INVAL ? ',disabled-by-default-devtools.timeline.invalidationTracking' : ''), transferMode: 'ReportEvents' });
for (let i = 0; i < n; i++) {
  await frames();
  await page.evaluate(() => console.timeStamp('b0'));
  await loc.fill(value(i));
  await frames(); await frames();
  await page.evaluate(() => console.timeStamp('b1'));
}
await cdp.send('Tracing.end');
await done;
const names = new Map();
for (const e of events) if (e.name === 'thread_name') names.set(`${e.pid}:${e.tid}`, e.args.name);
const main = new Set([...names].filter(([, v]) => v === 'CrRendererMain').map(([k]) => k));
const on = events.filter((e) => main.has(`${e.pid}:${e.tid}`)).sort((a, b) => a.ts - b.ts);
const marks = on.filter((e) => e.name === 'TimeStamp').map((e) => e.ts);
const by = new Map(); let total = 0;
for (let j = 3; j + 1 < marks.length; j += 2) {
  const [a, b] = [marks[j - 1], marks[j]];
  for (const t of on.filter((e) => e.name === 'ThreadControllerImpl::RunTask' && e.ph === 'X' && e.ts >= a && e.ts < b)) {
    total += t.dur;
    const src = `${t.args?.src_func ?? '?'}`;
    const kids = on.filter((e) => e !== t && e.ph === 'X' && e.ts >= t.ts && e.ts + e.dur <= t.ts + t.dur);
    // The task's label: its source, and its heaviest child that is not a generic wrapper.
    const skip = new Set(['RunTask', 'ThreadControllerImpl::RunTask', 'Receive mojo message', 'BlinkScheduler_PerformMicrotaskCheckpoint']);
    const top = kids.filter((k) => !skip.has(k.name)).sort((x, y) => y.dur - x.dur)[0];
    const key = `${src} / ${top ? top.name + (top.args?.data?.type ? ':' + top.args.data.type : '') : '-'}`;
    const v = by.get(key) || [0, 0]; v[0] += t.dur; v[1]++; by.set(key, v);
  }
}
const windows = Math.floor((marks.length - 2) / 2);
console.log(`${process.env.FLOOR ? 'floor' : 'page'} ${which}: ${windows} windows, ${(total / 1000 / windows).toFixed(2)} ms of tasks per window`);
for (const [k, [d, c]] of [...by].sort((x, y) => y[1][0] - x[1][0]).slice(0, 25)) console.log(`${(d / 1000 / windows).toFixed(2).padStart(7)} ms ${(c / windows).toFixed(1).padStart(5)}x  ${k}`);
{
  const want = ['Layout', 'UpdateLayoutTree', 'Paint', 'PrePaint', 'PaintArtifactCompositor::Update', 'Layerize', 'Commit', 'FunctionCall', 'HandlePostMessage', 'EventDispatch', 'TypingCommand::InsertText', 'Document::UpdateStyleAndLayout', 'HitTest', 'IntersectionObserverController::computeIntersections', 'LocalFrameView::NotifyResizeObservers', 'Blink.Paint.UpdateTime', 'LocalFrameView::pushPaintArtifactToCompositor', 'UpdateLayer'];
  const sum = new Map();
  for (let j = 3; j + 1 < marks.length; j += 2) {
    const [a, b] = [marks[j - 1], marks[j]];
    for (const e of on) if (e.ph === 'X' && e.ts >= a && e.ts < b && want.includes(e.name)) { const v = sum.get(e.name) || [0, 0]; v[0] += e.dur; v[1]++; sum.set(e.name, v); }
  }
  console.log('inclusive, per window:', [...sum].sort((x, y) => y[1][0] - x[1][0]).map(([k, [d, c]]) => `${k} ${(d / 1000 / windows).toFixed(2)} (${(c / windows).toFixed(1)}x)`).join('; '));
}
if (process.env.INVAL) {
  const inv = new Map();
  for (const e of on) if (/Invalidation/.test(e.name)) { const d = e.args?.data ?? {}; const k = `${e.name} ${d.nodeName ?? ''} ${d.reason ?? d.invalidationSet?.[0]?.classes ?? ''} ${d.changedAttribute ?? d.invalidatedSelectorId ?? ''}`; inv.set(k, (inv.get(k) || 0) + 1); }
  for (const [k, c] of [...inv].sort((x, y) => y[1] - x[1]).slice(0, 40)) console.log(`${(c / windows).toFixed(1).padStart(6)}x ${k}`);
}
await context.close();
server.close();

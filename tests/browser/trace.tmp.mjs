import { serve, launch, open, framesAtLeast } from './harness.mjs';
const { server, base } = await serve();
const context = await launch();
const { page } = await open(context, base, '/app/');
await page.setViewportSize({ width: 1400, height: 1000 });
await framesAtLeast(page, '.ftc', 1);
await page.waitForTimeout(1500);
const cdp = await context.newCDPSession(page);
const events = [];
cdp.on('Tracing.dataCollected', (d) => events.push(...d.value));
const done = new Promise((r) => cdp.on('Tracing.tracingComplete', r));
const loc = page.getByLabel(process.argv[2] || 'Fault time', { exact: true });
const vals = process.argv[2] === 'q(s)' ? Array.from({ length: 10 }, (_, i) => `1/(${(0.005 + i * 0.002).toFixed(3)}s+1)`) : Array.from({ length: 10 }, (_, i) => String(3 + i * 0.4));
for (const v of vals) { await loc.evaluate((e) => { e.focus(); e.select(); }); await page.waitForTimeout(50); }
await cdp.send('Tracing.start', { categories: 'devtools.timeline,disabled-by-default-devtools.timeline,toplevel,v8.execute,blink,disabled-by-default-devtools.timeline.stack', transferMode: 'ReportEvents' });
for (const v of vals) { await cdp.send('Input.insertText', { text: v }); await page.waitForTimeout(150); await cdp.send('Input.dispatchKeyEvent', { type: 'rawKeyDown', modifiers: 2, key: 'a', code: 'KeyA', windowsVirtualKeyCode: 65, commands: ['selectAll'] }); await cdp.send('Input.dispatchKeyEvent', { type: 'keyUp', modifiers: 2, key: 'a', code: 'KeyA', windowsVirtualKeyCode: 65 }); }
await cdp.send('Tracing.end');
await done;
const forced = {};
for (const e of events) if (e.name === 'UpdateLayoutTree' || e.name === 'Layout') { const st = (e.args && (e.args.beginData && e.args.beginData.stackTrace)) || (e.args && e.args.data && e.args.data.stackTrace); if (st) { const k = st.slice(0,3).map((f) => f.functionName + '@' + (f.url||'').split('/').pop()).join(' < '); forced[k] = (forced[k] || 0) + (e.dur||0)/1000; } }
console.log(forced);
// main thread of the renderer: thread with CrRendererMain
const names = {};
for (const e of events) if (e.ph === 'M' && e.name === 'thread_name') names[e.pid + ':' + e.tid] = e.args.name;
const agg = {};
for (const e of events) {
  const th = names[e.pid + ':' + e.tid] || '?';
  if (e.ph !== 'X' || !e.dur) continue;
  const k = th + ' | ' + e.name;
  agg[k] = (agg[k] || 0) + e.dur / 1000;
}
const rows = Object.entries(agg).filter(([k]) => new RegExp(process.env.TH || "CrRendererMain|Worker").test(k)).sort((a, b) => b[1] - a[1]).slice(0, 45);
for (const [k, v] of rows) console.log((v / vals.length).toFixed(2).padStart(8), k);
await context.close(); server.close();

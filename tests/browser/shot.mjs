// A full-page screenshot: node shot.mjs [url under /app/ or /site/] [out.png] [width] [selector to wait for]; prints the top-level boxes.
import { serve, launch, open, framesAtLeast } from './harness.mjs';
const { server, base } = await serve();
const context = await launch();
const { page } = await open(context, base, process.argv[2] || '/app/');
await page.setViewportSize({ width: Number(process.argv[4] || 1400), height: 1000 });
await framesAtLeast(page, process.argv[5] || '.ftc', 1);
await page.waitForTimeout(800);
await page.screenshot({ path: process.argv[3] || 'shot.png', fullPage: true });
console.log(await page.evaluate(() => [...document.querySelectorAll('.ftc > *, .ftc-root > *, body > *')].map((e) => `${e.tagName}.${e.className} y=${Math.round(e.getBoundingClientRect().top)} h=${Math.round(e.getBoundingClientRect().height)}`).join('\n')));
await context.close(); server.close();

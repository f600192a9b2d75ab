import { serve, launch, open, framesAtLeast } from './harness.mjs';
const { server, base } = await serve();
const context = await launch();
const { page } = await open(context, base, '/app/' + (process.argv[2] || ''));
await page.setViewportSize({ width: 1400, height: 1000 });
await framesAtLeast(page, '.ftc', 1);
await page.waitForTimeout(800);
await page.screenshot({ path: '/tmp/shot.png', fullPage: true });
await context.close(); server.close();

// Runs an outside measurement of the page (../shared/bench/edit_cost.mjs, given as
// the argument) on dist/, served by harness.mjs on a free port. The script is copied
// next to this one for the run, so that it finds playwright-core, and removed after.
// Usage: node outside.mjs PATH/edit_cost.mjs [SUFFIX] ; exits with the script's code.
// SUFFIX follows /app/ in the page's URL (a fragment: the floor page's '#spin=6').
import fs from 'node:fs';
import path from 'node:path';
import { spawn } from 'node:child_process';
import { serve } from './harness.mjs';

const here = path.dirname(new URL(import.meta.url).pathname);
const copy = path.join(here, '.outside.mjs');
fs.copyFileSync(process.argv[2], copy);
const { server, base } = await serve();
let code = 1;
try {
  const child = spawn(process.execPath, [copy, base + '/app/' + (process.argv[3] || '')], { stdio: 'inherit', cwd: here });
  code = await new Promise((done) => child.on('exit', (c) => done(c ?? 1)));
} finally {
  fs.rmSync(copy, { force: true });
  server.close();
}
process.exit(code);

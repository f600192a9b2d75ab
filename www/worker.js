// The engine's worker: the same wasm as the page, loaded once per page and
// shared by every widget on it (src/web/worker/mod.rs). Messages that arrive
// while the wasm loads wait in a queue.
import init, { worker_message } from './ftc-playground.js';

const queue = [];
let ready = false;
self.onmessage = (e) => (ready ? worker_message(e.data) : queue.push(e.data));
await init({ module_or_path: new URL('./ftc-playground_bg.wasm', import.meta.url) });
ready = true;
for (const m of queue.splice(0)) worker_message(m);

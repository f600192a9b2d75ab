// Starts the playground page. Trunk's inline loader is off (Trunk.toml) so the
// Content-Security-Policy can forbid inline scripts.
import init, { mount_playground, set_worker_factory, debug_panic } from './ftc-playground.js';
import { workerFactory } from './worker-factory.js';
import { attachSliders } from './sliders.js';

await init({ module_or_path: new URL('./ftc-playground_bg.wasm', import.meta.url) });
set_worker_factory(workerFactory(new URL('.', import.meta.url)));
const app = document.getElementById('app');
mount_playground(app);
attachSliders(app, app);
// The browser tests use this to check that the page survives a panic.
window.__ftcDebugPanic = debug_panic;

// The embeddable widget: <script type="module" src=".../embed.js"></script>, then
// <ftc-playground g1="..." q="..." fault-time="10" plots="fig4,recovery" inputs="q,fault_time">.
// Each element is an independent handle; the wasm is loaded once per page.
const base = new URL('.', import.meta.url);
let ready = null;
function load() {
  if (!ready) {
    ready = import(new URL('ftc-playground.js', base).href).then(async (m) => {
      await m.default({ module_or_path: new URL('ftc-playground_bg.wasm', base) });
      m.set_worker_url(new URL('worker.js', base).href);
      return m;
    });
  }
  return ready;
}

class FtcPlayground extends HTMLElement {
  connectedCallback() {
    if (this.mounted) return;
    this.mounted = true;
    load().then((m) => m.mount_widget(this)).catch((e) => {
      this.textContent = 'The FTC widget could not start: ' + e;
    });
  }
}

if (!customElements.get('ftc-playground')) {
  customElements.define('ftc-playground', FtcPlayground);
}

// The embeddable widget: <script type="module" src=".../embed.js"></script>, then
// <ftc-playground g1="..." q="..." fault-time="10" plots="fig4,recovery" inputs="q,fault_time">.
// Each element is an independent handle, drawn in its own shadow root with its own
// styles (widget.css), so it neither restyles its host page nor is restyled by it.
// The wasm is loaded once per page, and one worker simulates for every widget.
const base = new URL('.', import.meta.url);
let ready = null;
let sliders = null;
function load() {
  if (!ready) {
    ready = Promise.all([
      import(new URL('ftc-playground.js', base).href),
      import(new URL('worker-factory.js', base).href),
      import(new URL('sliders.js', base).href),
    ]).then(async ([m, f, s]) => {
      await m.default({ module_or_path: new URL('ftc-playground_bg.wasm', base) });
      m.set_worker_factory(f.workerFactory(base));
      sliders = s;
      return m;
    });
  }
  return ready;
}

// The scenario attributes, scenario::FIELD_TABLE's `attr` in its order (a
// native test holds the two equal): a change to one of them on a mounted
// widget is an edit of that field.
const SCENARIO_ATTRIBUTES = [
  'g1', 'g2', 'q', 'estimator-q', 'r1', 'r2', 'fault-time', 'mode', 'severity', 'plant-g1', 'plant-g2',
  'params', 't-end', 'dt', 'fault-value', 'repair-time', 'fault-when', 'u2-limit', 'estimator-input',
  'detect-threshold', 'detect-dwell', 'compensate', 'noise-rms', 'noise-seed', 'noise-dt',
];

class FtcPlayground extends HTMLElement {
  static get observedAttributes() { return SCENARIO_ATTRIBUTES; }

  attributeChangedCallback(name, old, value) {
    if (this.handle === undefined || old === value) return;
    const h = this.handle;
    load().then((m) => m.set_widget_attribute(h, name, value ?? ''));
  }

  connectedCallback() {
    if (this.starting || this.handle !== undefined) return;
    this.starting = true;
    const shadow = this.shadowRoot || this.attachShadow({ mode: 'open' });
    const css = document.createElement('link');
    css.rel = 'stylesheet';
    css.href = new URL('widget.css', base).href;
    const box = document.createElement('div');
    shadow.replaceChildren(css, box);
    load().then((m) => {
      this.starting = false;
      // Removed again before the wasm was ready: nothing to mount.
      if (this.isConnected) {
        this.handle = m.mount_widget(this, box);
        sliders.attachSliders(box, this);
      }
    }).catch((e) => {
      this.starting = false;
      box.textContent = 'The FTC widget could not start: ' + e;
    });
  }

  disconnectedCallback() {
    if (this.handle === undefined) return;
    const h = this.handle;
    this.handle = undefined;
    load().then((m) => m.unmount_widget(h));
  }
}

if (!customElements.get('ftc-playground')) {
  customElements.define('ftc-playground', FtcPlayground);
}

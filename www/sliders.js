// The parameters' sliders: one per definition of the Parameters field,
// `k=1.2`, or `k=1.2 in 0.5..2` with its range. A drag rewrites that value in
// the field's text and sends the field the events typing sends, so the edit
// loop (src/web/page/frame.rs) takes it as an edit of the field, and so of every
// field that names the parameter: a preview while it moves, the full run when
// it is let go. The text's own parser is the Rust one (src/param.rs): a text it
// refuses shows its error at the field, and the sliders stay as they were.
// This file is JavaScript, not part of the wasm, while the page's wasm is at
// its size budget (ARCHITECTURE.md, "Decisions").

const STEPS = 1000;
// Fields whose text may name a parameter, for the "in G1(s), q(s)" note.
const USERS = ['g1', 'g2', 'q', 'Q', 'plant_g1', 'plant_g2', 'r1', 'r2', 'fault_when'];

/// The definitions with where each value is written, or null if a part does not read.
function definitions(text) {
  const out = [];
  let start = 0;
  for (const part of text.split(/[,;\n]/)) {
    const at = start;
    start += part.length + 1;
    if (!part.trim()) continue;
    const m = /^(\s*)([A-Za-z_]\w*)(\s*=\s*)(\S+?)(?:\s+in\s+(\S+?)\s*\.\.\s*(\S+))?\s*$/.exec(part);
    if (!m) return null;
    const value = Number(m[4]);
    const range = m[5] === undefined ? null : [Number(m[5]), Number(m[6])];
    if (!Number.isFinite(value) || (range && !(range[0] < range[1]))) return null;
    const from = at + m[1].length + m[2].length + m[3].length;
    out.push({ name: m[2], value, from, to: from + m[4].length, range });
  }
  return out;
}

/// The slider's range and scale: the definition's own (by ratio when it spans
/// 20x or more above zero), else a decade either side of a positive value by
/// ratio, ±10|v| for a negative one, ±1 for zero.
function defaultRange(d) {
  if (d.range) return [d.range[0], d.range[1], d.range[0] > 0 && d.range[1] / d.range[0] >= 20];
  if (d.value > 0) return [d.value / 10, d.value * 10, true];
  if (d.value < 0) return [10 * d.value, -10 * d.value, false];
  return [-1, 1, false];
}

const valueAt = (pos, [lo, hi, log]) => {
  const f = Math.min(1, Math.max(0, pos / STEPS));
  return log ? lo * Math.pow(hi / lo, f) : lo + (hi - lo) * f;
};
const positionOf = (v, [lo, hi, log]) =>
  Math.min(STEPS, Math.max(0, STEPS * (log ? Math.log(v / lo) / Math.log(hi / lo) : (v - lo) / (hi - lo))));
// Four significant digits: what a drag can mean, and a short text.
const rounded = (v) => String(Number(v.toPrecision(4)) || 0);
const put = (e, text) => { if (e.textContent !== text) e.textContent = text; };
const names = (text, name) => new RegExp(`(^|[^A-Za-z0-9_])${name}($|[^A-Za-z0-9_])`).test(text);

/// Adds the sliders to the handle under `root` (the page's or a widget's), if
/// it shows the Parameters field; `host` carries the handle's frame count,
/// which moves after every answer (a link, a preset, Back: texts set without events).
export function attachSliders(root, host) {
  const field = root.querySelector('.ftc-field[data-field="params"]');
  const input = field?.querySelector('input');
  if (!input) return;
  const box = document.createElement('div');
  box.className = 'ftc-params';
  field.insertBefore(box, field.querySelector('.ftc-msg'));
  let key = null;
  const sync = () => {
    const defs = definitions(input.value);
    if (!defs) return;
    const k = defs.map((d) => `${d.name}${d.range}`).join(';');
    if (k !== key) {
      key = k;
      box.replaceChildren(...defs.map((d) => {
        const row = document.createElement('label');
        row.className = 'ftc-param';
        const name = document.createElement('span');
        name.className = 'ftc-param-name';
        name.textContent = d.name;
        const s = document.createElement('input');
        Object.assign(s, { type: 'range', min: 0, max: STEPS, step: 1, className: 'ftc-param-slider', disabled: input.disabled });
        s.dataset.param = d.name;
        s.setAttribute('aria-label', `parameter ${d.name} (slider)`);
        const value = document.createElement('output');
        value.className = 'ftc-param-value';
        const use = document.createElement('span');
        use.className = 'ftc-param-use';
        row.append(name, s, value, use);
        return row;
      }));
    }
    defs.forEach((d, i) => {
      const row = box.children[i];
      const s = row.querySelector('input');
      // The range stays while the value is inside it, so a drag does not move its own scale.
      if (!s.range || !(d.value >= s.range[0] && d.value <= s.range[1])) {
        s.range = defaultRange(d);
        row.title = `${d.name} from ${s.range[0]} to ${s.range[1]}${s.range[2] ? ', by ratio' : ''}`;
      }
      // Written only where they change: this runs after every frame, live mode's too.
      const pos = String(Math.round(positionOf(d.value, s.range)));
      if (s.value !== pos) s.value = pos;
      put(row.querySelector('output'), String(d.value));
      const users = USERS.filter((f) => names(root.querySelector(`.ftc-field[data-field="${f}"] input`)?.value ?? '', d.name))
        .map((f) => root.querySelector(`.ftc-field[data-field="${f}"] label`).textContent);
      put(row.querySelector('.ftc-param-use'), users.length ? `in ${users.join(', ')}` : 'unused');
    });
  };
  const drag = (ev, commit) => {
    const s = ev.target;
    if (!s.dataset?.param) return;
    const d = (definitions(input.value) || []).find((x) => x.name === s.dataset.param);
    if (!d) return;
    const v = rounded(valueAt(Number(s.value), s.range));
    put(s.nextElementSibling, v);
    input.value = input.value.slice(0, d.from) + v + input.value.slice(d.to);
    input.dispatchEvent(new Event('input'));
    if (commit) input.dispatchEvent(new Event('change'));
  };
  box.addEventListener('input', (ev) => { ev.stopPropagation(); drag(ev, false); });
  box.addEventListener('change', (ev) => { ev.stopPropagation(); drag(ev, true); });
  input.addEventListener('change', sync);
  new MutationObserver(sync).observe(host, { attributes: true, attributeFilter: ['data-frames'] });
  sync();
}

// Trunk's post_build hook (Trunk.toml): gives the wasm's imports and exports short names.
// wasm-bindgen names each import `__wbg_<method>_<16 hex digits>` in the module
// "./ftc-playground_bg.js": 204 names whose hashes gzip cannot shrink, about 3.5 KB
// of the page's 300 KiB budget. This renames them in the import section of the
// wasm and in the one object of the JS glue that provides them, and nowhere else;
// and each export the glue reads only as `wasm.NAME` (the closures' invoke
// shims, __wbindgen_malloc, …), in the export section and at those reads. Code
// and data are copied byte for byte. The build fails, naming what it
// did not find, if the glue's shape is not the one it knows (wasm-bindgen is pinned).
import { readFileSync, writeFileSync } from "node:fs";
import { join } from "node:path";

const dir = process.env.TRUNK_STAGING_DIR || process.argv[2];
if (!dir) fail("no directory: run by trunk (TRUNK_STAGING_DIR) or give it as the argument");
const wasmPath = join(dir, "ftc-playground_bg.wasm");
const gluePath = join(dir, "ftc-playground.js");
const MODULE = "./ftc-playground_bg.js";
const SHORT_MODULE = "w";

function fail(why) {
  console.error(`short-imports: ${why}`);
  process.exit(1);
}

// LEB128, as the binary format writes every count and length.
function readU32(b, at) {
  let value = 0, shift = 0, byte;
  do {
    byte = b[at++];
    value += (byte & 0x7f) * 2 ** shift;
    shift += 7;
  } while (byte & 0x80);
  return [value, at];
}
function u32(n) {
  const out = [];
  do {
    let byte = n & 0x7f;
    n = Math.floor(n / 128);
    if (n) byte |= 0x80;
    out.push(byte);
  } while (n);
  return out;
}
const utf8 = new TextDecoder("utf-8", { fatal: true });
const bytesOf = (s) => [...u32(Buffer.byteLength(s)), ...Buffer.from(s)];
// A name of the binary format (its length, then UTF-8), and where it ends.
function readName(b, at) {
  const [len, start] = readU32(b, at);
  return [utf8.decode(b.subarray(start, start + len)), start + len];
}
// A name as a regular expression's text (wasm-bindgen's names hold `$` at most).
const escaped = (name) => name.replace(/\$/g, "\\$");

// Short names a JS object key can be without quotes: a, b, …, Z, aa, ab, …
const LETTERS = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ";
function shortName(i) {
  let s = "";
  do {
    s = LETTERS[i % LETTERS.length] + s;
    i = Math.floor(i / LETTERS.length) - 1;
  } while (i >= 0);
  return s;
}

const wasm = readFileSync(wasmPath);
if (wasm.readUInt32LE(0) !== 0x6d736100) fail(`${wasmPath} is not a wasm module`);
let at = 8, importSection = null, exportSection = null;
while (at < wasm.length) {
  const id = wasm[at];
  const [size, body] = readU32(wasm, at + 1);
  if (id === 2) importSection = { start: at, body, end: body + size };
  if (id === 7) exportSection = { start: at, body, end: body + size };
  at = body + size;
}
if (!importSection) fail(`${wasmPath} has no import section`);
if (!exportSection || exportSection.start < importSection.start) fail(`${wasmPath}: no export section after the imports`);

// Each import: module, field, then its kind's description, copied unchanged.
const renames = new Map();
let [count, p] = readU32(wasm, importSection.body);
const out = [...u32(count)];
for (let i = 0; i < count; i++) {
  let module, field;
  [module, p] = readName(wasm, p);
  [field, p] = readName(wasm, p);
  const descStart = p;
  const kind = wasm[p++];
  if (kind === 0) [, p] = readU32(wasm, p); // a function: its type index
  else if (kind === 1) { p++; const flags = wasm[p++]; [, p] = readU32(wasm, p); if (flags & 1) [, p] = readU32(wasm, p); } // a table
  else if (kind === 2) { const flags = wasm[p++]; [, p] = readU32(wasm, p); if (flags & 1) [, p] = readU32(wasm, p); } // a memory
  else if (kind === 3) p += 2; // a global: its value type and mutability
  else fail(`import ${field}: kind ${kind} is not one this hook knows`);
  if (module === MODULE) {
    if (!renames.has(field)) renames.set(field, shortName(renames.size));
    out.push(...bytesOf(SHORT_MODULE), ...bytesOf(renames.get(field)));
  } else {
    out.push(...bytesOf(module), ...bytesOf(field));
  }
  out.push(...wasm.subarray(descStart, p));
}
if (p !== importSection.end) fail("the import section did not end where its size says");
if (renames.size === 0) fail(`no import from "${MODULE}": already renamed, or the glue changed`);

// The glue, read now: an export is renamed only where every mention is a read `wasm.NAME`.
let glue = readFileSync(gluePath, "utf8");
const mentions = (name, prefix = "") => glue.match(new RegExp(`${prefix}\\b${escaped(name)}\\b`, "g"))?.length ?? 0;
const exportRenames = new Map();
let [exportCount, q] = readU32(wasm, exportSection.body);
const exportsOut = [...u32(exportCount)];
for (let i = 0; i < exportCount; i++) {
  let name;
  [name, q] = readName(wasm, q);
  const descStart = q;
  q++; // the kind
  [, q] = readU32(wasm, q); // the index
  const reads = mentions(name, "wasm\\.");
  const short = reads > 0 && reads === mentions(name) ? `x${shortName(exportRenames.size)}` : name;
  if (short !== name) exportRenames.set(name, short);
  exportsOut.push(...bytesOf(short), ...wasm.subarray(descStart, q));
}
if (q !== exportSection.end) fail("the export section did not end where its size says");

// The glue: `function __wbg_get_imports() { const import0 = { name: function… }; return { "./ftc-playground_bg.js": import0 }; }`.
const begin = glue.indexOf("function __wbg_get_imports() {");
const finish = glue.indexOf(`"${MODULE}": import0,`, begin);
if (begin < 0 || finish < 0) fail(`${gluePath}: __wbg_get_imports and its "${MODULE}" entry not found`);
let body = glue.slice(begin, finish);
for (const [long, short] of renames) {
  const key = new RegExp(`(\\n\\s+)${escaped(long)}(: )`, "g");
  const found = body.match(key)?.length ?? 0;
  if (found !== 1) fail(`${gluePath}: the import ${long} is provided ${found} times, not once`);
  body = body.replace(key, `$1${short}$2`);
}
glue = glue.slice(0, begin) + body + `"${SHORT_MODULE}": import0,` + glue.slice(finish + MODULE.length + 12);
// Nothing else may name an import or the module: a use outside the object would fail only at run time.
for (const long of renames.keys()) {
  if (mentions(long)) fail(`${gluePath} still names ${long} after the renaming`);
}
if (glue.includes(MODULE)) fail(`${gluePath} still names the module "${MODULE}" after the renaming`);
for (const [long, short] of exportRenames) {
  glue = glue.replace(new RegExp(`wasm\\.${escaped(long)}\\b`, "g"), `wasm.${short}`);
  if (mentions(long)) fail(`${gluePath} still names the export ${long} after the renaming`);
}
// Both files are written only once both are checked.
const imports = Buffer.from([2, ...u32(out.length), ...out]);
const exports = Buffer.from([7, ...u32(exportsOut.length), ...exportsOut]);
writeFileSync(wasmPath, Buffer.concat([
  wasm.subarray(0, importSection.start), imports,
  wasm.subarray(importSection.end, exportSection.start), exports,
  wasm.subarray(exportSection.end),
]));
writeFileSync(gluePath, glue);
console.log(`short-imports: ${renames.size} imports and ${exportRenames.size} exports renamed in ${wasmPath}`);

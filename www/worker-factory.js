// Makes the engine's worker from www/worker.js beside this file. Where the page
// requires Trusted Types, the worker's URL goes through one policy named 'ftc'
// (created once per page, shared by main.js and embed.js) that accepts only a
// same-origin worker.js (README, "Embedding": the page's CSP must name it).
function policy() {
  if (!globalThis.trustedTypes) return null;
  if (!globalThis.__ftcTrustedTypes) {
    try {
      globalThis.__ftcTrustedTypes = trustedTypes.createPolicy('ftc', {
        createScriptURL: (u) => {
          const url = new URL(u, location.href);
          if (url.origin !== location.origin || !url.pathname.endsWith('/worker.js')) {
            throw new TypeError('ftc: not the playground worker: ' + u);
          }
          return url.href;
        },
      });
    } catch (e) {
      return null; // the page's CSP does not allow the policy name
    }
  }
  return globalThis.__ftcTrustedTypes;
}

export function workerFactory(base) {
  const url = new URL('worker.js', base).href;
  return () => {
    const p = policy();
    return new Worker(p ? p.createScriptURL(url) : url, { type: 'module' });
  };
}

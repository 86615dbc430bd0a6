// Makes the embedded three.js release files importable from one file on disk (see page.rs).
(function () {
  // Any error, a module's included, is shown at the top of the page (and in the console).
  window.addEventListener("error", (e) => {
    const box = document.getElementById("error");
    if (box) { box.hidden = false; box.textContent = "error: " + e.message; }
  });
  function bytes(id) {
    const text = document.getElementById(id).textContent;
    if (Uint8Array.fromBase64) return Uint8Array.fromBase64(text);
    const s = atob(text);
    const u = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
    return u;
  }
  const url = (part) => URL.createObjectURL(new Blob([part], { type: "text/javascript" }));
  const core = url(bytes("three-core"));
  const specifier = "'./three.core.js'";
  const module = new TextDecoder().decode(bytes("three-module"));
  if (!module.includes(specifier)) throw new Error("three.module.js does not import " + specifier);
  const map = document.createElement("script");
  map.type = "importmap";
  map.textContent = JSON.stringify({
    imports: {
      "three": url(module.split(specifier).join(JSON.stringify(core))),
      "three/addons/controls/OrbitControls.js": url(bytes("three-orbit-controls")),
    },
  });
  document.currentScript.after(map);
})();

// Loads the viewer in a page that must work offline and from file:// (the report,
// `simulate --animate`): the ES modules (three, its OrbitControls, viewer.js) sit in the
// page as <script type="text/plain" data-module="PATH">, each becomes a blob: URL, and
// their imports are pointed at those URLs. The served lab loads the same files by URL
// through an import map instead (web/index.html).
(function () {
  "use strict";
  function text(path) {
    var s = document.querySelector('script[data-module="' + path + '"]');
    if (!s) throw new Error("dicycle viewer: the page lacks " + path);
    return s.textContent;
  }
  function url(code) { return URL.createObjectURL(new Blob([code], { type: "text/javascript" })); }
  // Every `from 'SPEC'` / `from "SPEC"` naming spec, pointed at `to`.
  function point(code, spec, to) {
    var out = code.split("from '" + spec + "'").join("from '" + to + "'");
    return out.split('from "' + spec + '"').join('from "' + to + '"');
  }
  var core = url(text("vendor/three/three.core.js"));
  var three = url(point(text("vendor/three/three.module.js"), "./three.core.js", core));
  var orbit = url(point(text("vendor/three/addons/controls/OrbitControls.js"), "three", three));
  var viewer = point(point(text("viewer.js"), "three", three), "three/addons/controls/OrbitControls.js", orbit);
  import(url(viewer)).then(function (m) { m.mountAll(); }, function (e) {
    console.error("dicycle viewer: " + (e && e.message ? e.message : e));
  });
})();

// MathJax 3 for pymdownx.arithmatex (generic mode): \( \) inline, \[ \] display.
// MathJax itself is served by the site (docs/_ext/offline_mathjax.py): no CDN.
window.MathJax = {
  tex: {
    inlineMath: [["\\(", "\\)"]],
    displayMath: [["\\[", "\\]"]],
    processEscapes: true,
    processEnvironments: true,
  },
  options: {
    ignoreHtmlClass: ".*|",
    processHtmlClass: "arithmatex",
  },
};

// Material's instant navigation swaps pages without a reload: typeset each new page.
// document$ also emits the page first loaded, which MathJax's startup typesets: clearing
// MathJax's output cache then (MathJax served by the site is often ready by that time)
// would drop the CSS of the glyphs already drawn, and the formulas would show blank.
let firstPage = true;
if (typeof document$ !== "undefined") {
  document$.subscribe(() => {
    if (firstPage) {
      firstPage = false;
      return;
    }
    if (window.MathJax && MathJax.startup && MathJax.typesetPromise) {
      MathJax.startup.output.clearCache();
      MathJax.typesetClear();
      MathJax.texReset();
      MathJax.typesetPromise();
    }
  });
}

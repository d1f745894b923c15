"""The settings of the docs that make them work offline and readable (imported by conf.py, and
by tests/test_docs_offline.py for its small build).

* MathJax is served with the site: ``_static/mathjax/tex-chtml.js`` (MathJax 3.2.2 from the npm
  package ``mathjax``, Apache-2.0, its licence beside it; ``_static/mathjax/README.md``), so a
  formula renders with no network instead of showing raw TeX (Sphinx's default loads MathJax
  from a CDN). The CHTML output finds its fonts relative to the script, in
  ``_static/mathjax/output/chtml/fonts/woff-v2/``.
* ``_static/tables.css`` lets table cells wrap, so that a wide column (the scenario reference's
  "meaning") is not cut off.
"""

html_static_path = ["_static"]
mathjax_path = "mathjax/tex-chtml.js"
html_css_files = ["tables.css"]
#: the vendored files are not pages
exclude_static = ["_static"]

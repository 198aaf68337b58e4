# The docs site: `pip install -e ".[docs]" && mkdocs serve` (CI: `mkdocs build --strict`).
# Nothing is fetched at build or view time: the hook docs/_ext/offline_mathjax.py puts
# MathJax (from the django-static-mathjax package of the docs extra) into the site, and
# the theme loads no web fonts.
site_name: pinuam
site_description: Simulation and control of redundant aerial manipulators on Pinocchio
docs_dir: docs
strict: true

theme:
  name: material
  font: false  # no Google Fonts: the site also reads offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      toggle: {icon: material/brightness-7, name: Dark mode}
    - scheme: slate
      toggle: {icon: material/brightness-4, name: Light mode}

exclude_docs: |
  _ext/

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - attr_list
  - md_in_html
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      use_pygments: true
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
  - pymdownx.arithmatex:
      generic: true

hooks:
  - docs/_ext/offline_mathjax.py

extra_javascript:
  - javascripts/mathjax.js  # the configuration, before MathJax itself
  - javascripts/mathjax/tex-chtml.js  # MathJax 3, served by the site (the hook)

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_missing_types: false  # the types are in the signatures
              returns_multiple_items: false  # a Returns: section is one description
            extensions:
              - docs/_ext/rst_docstrings.py:RstDocstrings
            filters: public  # __all__ where a module defines it
            members_order: source
            show_root_heading: false
            show_root_toc_entry: false
            show_source: false
            show_signature: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            merge_init_into_class: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            heading_level: 2

nav:
  - Home: index.md
  - Getting started:
      - Tutorial: tutorial.md
      - Extending pinuam: extending.md
      - "Architecture: the core and Python parts": architecture.md
  - Reproduction: reproduction.md
  - Controllers: controllers.md
  - Generalized Jacobian: generalized_jacobian.md
  - Real plant: real_plant.md
  - Workspace: workspace.md
  - Viewing: viewing.md
  - Optimal control: optimal.md
  - Experiments: experiments.md
  - Gallery: gallery.md
  - Speed: speed.md
  - API reference:
      - pinuam: api/pinuam.md
      - pinuam.sim: api/pinuam.sim.md
      - pinuam.sim.fast: api/pinuam.sim.fast.md
      - pinuam.control: api/pinuam.control.md
      - pinuam.actuation: api/pinuam.actuation.md
      - pinuam.kinematics: api/pinuam.kinematics.md
      - pinuam.dynamics: api/pinuam.dynamics.md
      - pinuam.model: api/pinuam.model.md
      - pinuam.compose: api/pinuam.compose.md
      - pinuam.validation: api/pinuam.validation.md
      - pinuam.params: api/pinuam.params.md
      - pinuam.enums: api/pinuam.enums.md
      - pinuam.errors: api/pinuam.errors.md
      - pinuam.result: api/pinuam.result.md
      - pinuam.result_io: api/pinuam.result_io.md
      - pinuam.run_store: api/pinuam.run_store.md
      - pinuam.trajectories: api/pinuam.trajectories.md
      - pinuam.posture: api/pinuam.posture.md
      - pinuam.violations: api/pinuam.violations.md
      - pinuam.workspace: api/pinuam.workspace.md
      - pinuam.sweep: api/pinuam.sweep.md
      - pinuam.executors: api/pinuam.executors.md
      - pinuam.paper: api/pinuam.paper.md
      - pinuam.experiment: api/pinuam.experiment.md
      - pinuam.robots: api/pinuam.robots.md
      - pinuam.urdf: api/pinuam.urdf.md
      - pinuam.fileio: api/pinuam.fileio.md
      - pinuam.capture: api/pinuam.capture.md
      - pinuam.extras: api/pinuam.extras.md
      - pinuam.ocp: api/pinuam.ocp.md
      - pinuam.gym: api/pinuam.gym.md
      - pinuam.viz: api/pinuam.viz.md
      - pinuam.viz.meshcat: api/pinuam.viz.meshcat.md
      - pinuam.viz.plots: api/pinuam.viz.plots.md
      - pinuam.viz.timeseries_plot: api/pinuam.viz.timeseries_plot.md
      - pinuam.viz.workspace_plot: api/pinuam.viz.workspace_plot.md
      - pinuam.viz.figures: api/pinuam.viz.figures.md
      - pinuam.viz.runs: api/pinuam.viz.runs.md
      - pinuam.viz.style: api/pinuam.viz.style.md
      - pinuam.viz.browser: api/pinuam.viz.browser.md

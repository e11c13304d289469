site_name: chainedform
site_description: Exact motion planning for nonholonomic systems in chained form
repo_url: https://github.com/chainedform/chainedform
repo_name: chainedform/chainedform
docs_dir: docs
site_dir: build/site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

nav:
  - Home: index.md
  - Getting started: getting_started.md
  - User guide:
      - The paper's example: guide/paper_example.md
      - The state-switching family: state_switching.md
      - "State switching: benchmark": family_table.md
      - Optimal planners: guide/optimal.md
      - Minimum energy: min_energy.md
      - Minimum time: min_time.md
      - Any chained form: guide/chained_forms.md
      - Planners on every chained form: models.md
      - Longer chains: chained_sequences.md
      - Vehicles: vehicles.md
      - Closed-loop tracking: tracking.md
      - "Tracking: robustness": robustness.md
      - Working with python-control, CasADi and pandas: guide/interop.md
      - What every plan is checked for: guide/checks.md
  - Comparison:
      - chainedform and the tools you know: tools.md
      - Comparison of the planning methods: comparison.md
      - Kinematic car against flatsys: flatsys_comparison.md
      - Planning speed: plan_speed.md
  - The mathematics: mathematics.md
  - API reference:
      - Overview: api/index.md
      - Planning: api/planning.md
      - Models, problems and plans: api/plans.md
      - Segments and profiles: api/segments.md
      - Files, simulation and figures: api/io.md
      - Planners: api/planners.md
      - Vehicles: api/vehicles.md
      - Tracking: api/tracking.md
      - Interoperability: api/interop.md
      - Comparison campaign: api/compare.md
      - Errors: api/errors.md
  - Contributing: CONTRIBUTING.md

validation:
  anchors: warn

exclude_docs: |
  snippets/

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.snippets:
      base_path: [docs/snippets]
      check_paths: true

extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - markdown-exec
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false
            docstring_section_style: table
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            merge_init_into_class: true
            filters: ["!^_"]
            heading_level: 2

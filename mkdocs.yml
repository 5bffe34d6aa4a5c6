# The documentation site: `make docs` builds it into site/ (make test builds it with --strict, so a
# broken reference fails). MkDocs Material and mkdocstrings (the API reference from the docstrings and
# python/treedyn/_core.pyi); nothing here fetches anything at build time.
site_name: treedyn
site_description: Rigid-body dynamics for kinematic trees (RNEA, CRBA, ABA, Jacobians) from URDF and MJCF, with a Rust core
docs_dir: docs
site_dir: site
# the build helpers beside the pages are not pages
exclude_docs: |
  *.py
# in strict mode each of these fails the build: a link to a missing page or heading, a page left out of nav
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
theme:
  name: material
  font: false            # the system's fonts: no request to a font service
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/hooks.py        # the CLI page from treedyn.cli's argparse parser
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:   # bench/*.md included in the benchmarks page
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            # the compiled treedyn._core is read from its stubs (_core.pyi), never inspected: the
            # docstrings the stubs lack come from the compiled module through this extension
            allow_inspection: false
            extensions:
              - docs/griffe_core.py:CoreDocstrings
            docstring_style: google
            members_order: source
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            show_symbol_type_heading: true
            merge_init_into_class: true
            filters: ["!^_"]
nav:
  - Home: index.md
  - Install and extras: install.md
  - Conventions: conventions.md
  - Model formats: formats.md
  - The lecture's notation: notation.md
  - Command line: cli.md
  - Interop: interop.md
  - Benchmarks: benchmarks.md
  - API reference:
      - api/index.md
      - Model: api/model.md
      - Simulation and rollouts: api/simulation.md
      - Constraints: api/constraints.md
      - Control and controllers: api/control.md
      - Identification: api/identification.md
      - Models, self-checks, errors: api/misc.md
      - Interop: api/interop.md

# The documentation site: `pip install -e '.[docs]' && mkdocs build --strict` (CI does this in .ci/run),
# `mkdocs serve` to read it locally. Pages are docs/*.md; the API reference is generated from the
# docstrings by mkdocstrings-python (docs/reference/).
site_name: arm_async
site_description: The ROS simple_arm lesson rebuilt as structured-concurrency robotics
repo_name: arm_async
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  *.py
  bench.json
  figures/*.json

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest
  palette:
    - scheme: default

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The lesson step by step: lesson.md
  - The async API: async-api.md
  - Safety rules: safety.md
  - Any arm: any-arm.md
  - The harness: harness.md
  - Mutation testing: mutation.md
  - Beyond one process: remote.md
  - The wire: wire.md
  - ROS 2: ros2.md
  - See it and keep it: viz.md
  - How it works: how-it-works.md
  - Benchmark: benchmark.md
  - API reference:
      - arm_async: reference/arm_async.md
      - arm_async.testing: reference/testing.md
      - arm_async.remote: reference/remote.md
      - arm_async.viz: reference/viz.md
      - trajectories: reference/trajectories.md
  - About these docs: about.md

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

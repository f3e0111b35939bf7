# The documentation site: `mkdocs build --strict -f .mkdocs.yml` (Debian's
# mkdocs; the test suite builds it into build/site and fails on a broken
# link or a page left out of the navigation).
site_name: sbv
site_description: How wrong a particle-splatting renderer is, where, and at what cost
docs_dir: docs
site_dir: build/site
theme:
  name: mkdocs
markdown_extensions:
  - tables
  - toc:
      permalink: true
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Your own scene: your-own-scene.md
  - Checking a renderer: checking-a-renderer.md
  - sbv on real renderers: real-renderers.md
  - CI recipes: ci.md
  - Metrics: metrics.md
  - Popping, measured exactly: popping.md
  - The error budget: budget.md
  - Glossary: glossary.md
  - Commands: commands.md
  - Command reference: cli.md
  - Bad input: bad-input.md
  - C++ and Python API: api.md
  - Sweeps: sweeps.md
  - Scenes: scenes.md
  - Numerical stress: stress.md
  - Performance: performance.md
  - Run time against error: run-time-vs-error.md
  - Design: design.md
  - Source layout: layout.md
  - Contributing: contributing.md
  - Changelog: changelog.md

# The manual as a site: `python3 -m mkdocs serve` to read it, `python3 -m mkdocs build --strict`
# (as CI runs it) to check it. docs/hooks.py writes the generated references and shows
# BENCHMARKS.md, RELIABILITY.md and sitl_stub/README.md, which stay where other files link to them.
site_name: swarmctl
site_description: Simultaneous area coverage and radio relay positioning for PX4 quadcopter swarms over MAVSDK
docs_dir: docs
site_dir: site
theme:
  name: mkdocs
hooks:
  - docs/hooks.py
# the hook and its data live beside the pages, but are no pages
exclude_docs: |
  *.py
  mission_fields.yaml
  __pycache__/
# every kind of bad link is a warning, so that --strict fails on it
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  not_found: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Using swarmctl:
      - The doors: doors.md
      - Mission file: mission-file.md
      - Offline simulation: simulate.md
      - Flying a mission: flying.md
      - The operator's console: console.md
      - Policies: policies.md
      - Long-term patrol: patrol.md
  - Reference:
      - Mission file reference: mission-reference.md
      - Command-line reference: cli-reference.md
      - Run log format: run-log.md
  - Design:
      - Controller design: controller.md
      - Architecture: architecture.md
      - sitl_stub: sitl-stub.md
      - Testing your code: testing-your-code.md
  - Results:
      - Reproducing the chapter: chapter.md
      - Benchmarks: benchmarks.md
      - Reliability: reliability.md

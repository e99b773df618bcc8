# The documentation site: `mkdocs build --strict` (tests/test_docs_site.py builds it on every test run;
# `mkdocs serve` previews it). The manual first (tasks), then the reference; the API pages are
# generated from the docstrings by mkdocstrings.
site_name: mjrotor
site_description: A MuJoCo simulator for multirotors of any flat (or tilted) configuration
docs_dir: docs
site_dir: site
strict: true
theme:
  name: readthedocs  # MkDocs' own; no theme package to install
  navigation_depth: 3
markdown_extensions:
  - tables
  - toc: {permalink: true}
  - admonition
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options: {show_source: false, docstring_style: sphinx, members_order: source, show_root_heading: true, heading_level: 2}
validation:
  nav: {omitted_files: warn, not_found: warn, absolute_links: warn}
  links:
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
    # links to the repository's files beside the docs (examples/, airframes/, scripts/) are not pages of
    # the site: tests/test_readme.py checks that each one resolves in the repository
    not_found: info
nav:
  - Home: index.md
  - Manual:
      - Fly an airframe: running.md
      - Describe an airframe: airframes.md
      - Recordings: recordings.md
      - Propulsion and endurance: propulsion.md
      - Control: control.md
      - Sweeps: sweeps.md
      - Fleets: fleets.md
      - Ground, take-off and landing: world.md
      - Scenes and many vehicles: scenes.md
      - Sensors and estimation: sensors.md
      - PX4 and ArduPilot: interop.md
      - Real flights: real-flights.md
      - Firmware in the loop: firmware.md
      - Learning: learning.md
  - Reference:
      - Physics and aerodynamics: physics.md
      - The compiled core: compiled-core.md
      - Architecture and conventions: architecture.md
      - Python API: api.md

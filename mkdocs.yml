# The docs site: `.venv/bin/mkdocs serve` to browse it, `.venv/bin/mkdocs build --strict` to
# check it (tests/test_docs.py does, in the suite). Pages live in docs/.
site_name: mavtwin
site_description: A MAVLink-connected UAV fleet trainer with a digital twin
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - User guides:
      - The two commands: getting-started.md
      - Simulated vehicles, then the trainer: guides/train-over-mavlink.md
      - Replay a telemetry log: guides/replay.md
      - A K that changes during training: guides/k-schedule.md
      - "Seeds: what one number fixes": guides/seeds.md
      - Training with real aircraft: guides/real-aircraft.md
      - Your own scenario: guides/your-scenario.md
      - What a run directory holds: guides/output-files.md
      - Troubleshooting: guides/troubleshooting.md
      - CPU and GPU: guides/cpu-gpu.md
      - The tests: guides/tests.md
      - Your own RL library: rl-libraries.md
  - The parts:
      - The simulator: simulator.md
      - What a simulated vehicle does: vehicle.md
      - The twin: twin.md
      - The link to each vehicle: link.md
      - The trainer: agent.md
      - Learning: learning.md
      - Training speed: speed.md
      - Fleets past four UAVs: fleets.md
      - The experiments: experiments.md
      - The world behind the wire: world.md
  - Vehicles:
      - SITL and real vehicles: sitl.md
      - Parity with the autopilots: parity.md
      - How the simulator is fitted: parity-model.md
  - Security: hardening.md
  - Results:
      - Where each result comes from: results.md
      - Benchmarks: benchmarks.md
      - Reproduce on paper-urban: results/reproduce-paper-urban/summary.md
      - World experiment on paper-urban: results/reproduce-paper-urban/world.md
      - K schedules on paper-urban: results/reproduce-paper-urban/schedules.md
      - Reproduce on paper-shadowed: results/reproduce-paper-shadowed/summary.md
      - World experiment on paper-shadowed: results/reproduce-paper-shadowed/world.md
      - K schedules on paper-shadowed: results/reproduce-paper-shadowed/schedules.md
      - Reproduce on paper: results/reproduce-paper/summary.md
      - K schedules on paper: results/reproduce-paper/schedules.md
      - The main job's run: results/main-job/report.md
      - "Earlier code: world, best-m4 at 1M": results/world-best-m4/paper-shadowed/world.md
  - Reference:
      - Command line: cli.md
  - Design:
      - Architecture: ARCHITECTURE.md
      - Where things live: layout.md
      - Design decisions: decisions.md

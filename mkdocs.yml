# The documentation site: `mkdocs build --strict` (extra [docs]); `mkdocs serve` to preview.
site_name: LuControl
site_description: Nonlinear longitudinal flight-control benchmark with Gymnasium environments
repo_name: LuControl
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  gen/
  leaderboard/LEADERBOARD.md
  leaderboard/README_SECTION.md
not_in_nav: |
  /oracle_bounds.md
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    absolute_links: warn
    unrecognized_links: warn
    anchors: warn

extra_css:
  - stylesheets/extra.css

theme:
  name: material
  font: false  # no web fonts: the site builds and reads offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

hooks:
  - docs/gen/hooks.py

plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen/gen_pages.py
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              ignore_init_summary: true
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: false
            separate_signature: true
            show_if_no_docstring: false

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - footnotes
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Environments:
      - envs/index.md
      - LuClimb-v0: envs/LuClimb-v0.md
      - LuPointToPoint-v0: envs/LuPointToPoint-v0.md
      - LuChallenge1-v0: envs/LuChallenge1-v0.md
      - LuChallenge2-v0: envs/LuChallenge2-v0.md
      - LuChallenge3-v0: envs/LuChallenge3-v0.md
      - Incremental actions:
          - LuClimbIncremental-v0: envs/LuClimbIncremental-v0.md
          - LuPointToPointIncremental-v0: envs/LuPointToPointIncremental-v0.md
          - LuChallenge1Incremental-v0: envs/LuChallenge1Incremental-v0.md
          - LuChallenge2Incremental-v0: envs/LuChallenge2Incremental-v0.md
          - LuChallenge3Incremental-v0: envs/LuChallenge3Incremental-v0.md
  - Tutorials:
      - Fly and plot a Lu controller: tutorials/fly-and-plot.md
      - Train PPO and score it: tutorials/train-ppo.md
      - Your own policy on the leaderboard: tutorials/own-policy.md
      - A point-to-point task and its oracle bound: tutorials/point-to-point-oracle.md
      - A Monte-Carlo study on Ray: tutorials/monte-carlo-ray.md
  - Guide:
      - Python API and policies: guide/python.md
      - The aircraft model: guide/model.md
      - The minimum-time climb: guide/climb.md
      - Lu's controllers: guide/controllers.md
      - NMPC: guide/nmpc.md
      - NMPC's failure classes: nmpc_failures.md
      - NMPC's ground margin: nmpc/nmpc_ground_margin.md
      - The oracle: oracle.md
      - Lu III on point-to-point tasks: lu3_diagnosis.md
      - Reinforcement learning: guide/rl.md
      - Learned agents on the Challenge tasks: guide/challenge_agents.md
      - Learned agents on the point-to-point family: guide/point_to_point_agents.md
      - Speed: guide/speed.md
      - Guarantees: guide/guarantees.md
      - Ray: guide/ray.md
  - Results:
      - Reproducing the paper: guide/reproduction.md
      - The reproduction report: reproduction/REPRODUCTION.md
      - Leaderboard: leaderboard/index.md
      - Challenge agents, learning curves: learning_curves/LEARNING_CURVES.md
      - Challenge agents warm-started from NMPC, learning curves: learning_curves_warm/LEARNING_CURVES.md
      - Challenge tasks from Table 1's starts, oracle bounds: learning_curves/start_bounds.md
      - Challenge task 2, training family to +200 ft, learning curve: learning_curves_task2_table1/LEARNING_CURVES.md
      - Challenge task 3, MachFirstRampReward for 5 M steps, learning curve: learning_curves_task3_machfirst/LEARNING_CURVES.md
      - SAC on Challenge task 1, learning curve: learning_curves_sac/LEARNING_CURVES.md
      - SAC on Challenge task 1 warm-started from NMPC, learning curve: learning_curves_sac_warm/LEARNING_CURVES.md
      - SAC on Challenge task 2 warm-started from NMPC, learning curve: learning_curves_sac_warm_task2/LEARNING_CURVES.md
      - SAC on Challenge task 3 warm-started from NMPC, learning curve: learning_curves_sac_warm_task3/LEARNING_CURVES.md
      - SAC on Challenge task 1 warm-started from NMPC at learning rate 3e-5, learning curve: learning_curves_sac_slow/LEARNING_CURVES.md
      - SAC on Challenge task 2 warm-started from NMPC at learning rate 3e-5, learning curve: learning_curves_sac_slow_task2/LEARNING_CURVES.md
      - SAC on Challenge task 3 warm-started from NMPC at learning rate 3e-5, learning curve: learning_curves_sac_slow_task3/LEARNING_CURVES.md
      - Point-to-point agents, learning curve: learning_curves_p2p/LEARNING_CURVES.md
      - Point-to-point agents warm-started from NMPC, learning curve: learning_curves_p2p_warm/LEARNING_CURVES.md
      - Point-to-point SAC agents warm-started from NMPC, learning curve: learning_curves_p2p_sac_warm/LEARNING_CURVES.md
      - Point-to-point agents warm-started from the speed-weighted NMPC, learning curve: learning_curves_p2p_warm_speed/LEARNING_CURVES.md
      - Point-to-point agents from six DAgger rounds, learning curve: learning_curves_p2p_warm_r6/LEARNING_CURVES.md
      - Point-to-point SAC agents from the six-round clone, learning curve: learning_curves_p2p_sac_r6/LEARNING_CURVES.md
      - Point-to-point agents against the oracle: point_to_point_agents/point_to_point_agents.md
      - SAC on the point-to-point family at learning rate 3e-5, two seeds: point_to_point_agents_sac_slow/point_to_point_agents.md
      - SAC from the six-round clone against the oracle: point_to_point_agents_sac_r6/point_to_point_agents.md
      - The second point-to-point suite's bounds: point_to_point_agents/oracle_bounds_seed2027.md
      - A third point-to-point suite's bounds (for choosing an expert): point_to_point_agents/oracle_bounds_seed2028.md
      - Entering the leaderboard: entering-the-leaderboard.md
  - Project:
      - Versions: versions.md
      - Changelog: changelog.md
      - Citing: citing.md
      - Architecture: architecture.md
  - API reference:
      - lucontrol_env: api/lucontrol_env.md
      - lucontrol_env.model: api/lucontrol_env.model.md
      - lucontrol_env.data: api/lucontrol_env.data.md
      - lucontrol_env.sim: api/lucontrol_env.sim.md
      - lucontrol_env.tasks: api/lucontrol_env.tasks.md
      - lucontrol_env.envs: api/lucontrol_env.envs.md
      - lucontrol_env.trajopt: api/lucontrol_env.trajopt.md
      - baselines: api/baselines.md
      - baselines.rl: api/baselines.rl.md
      - benchmarks: api/benchmarks.md
      - benchmarks.leaderboard: api/benchmarks.leaderboard.md
      - benchmarks.reproduction: api/benchmarks.reproduction.md
      - benchmarks.cli: api/benchmarks.cli.md

site_name: flexarm
site_description: Optimal control of an underactuated two-link arm (pendubot, acrobot) and the RealAIGym boards
docs_dir: docs
site_dir: site
strict: true
validation:  # every link and anchor checked: a broken one fails the strict build
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
    - navigation.top
    - toc.follow

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - tools/griffe_sphinx_roles.py:SphinxRoles  # Sphinx roles in docstrings shown as code
            docstring_style: numpy
            docstring_options:
              ignore_init_summary: true
            show_source: false
            show_root_heading: false
            show_root_toc_entry: false
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: true
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true

nav:
  - Getting started: index.md
  - Tutorials:
      - "Task 0: open-loop simulation": tutorials/task0_open_loop.md
      - "P1: a transition by Newton": tutorials/p1_transition.md
      - "P2: the swing-up": tutorials/p2_swingup.md
      - "P3: tracking by TV-LQR": tutorials/p3_tvlqr.md
      - "P4: tracking by MPC": tutorials/p4_mpc.md
      - "P5: the animation": tutorials/p5_animation.md
  - The canonical problems: problems.md
  - The RealAIGym boards: boards.md
  - Your own controller: own_controller.md
  - Training in Gymnasium: gym.md
  - Submitting to the leaderboard: leaderboard.md
  - API reference:
      - flexarm: reference/flexarm.md
      - flexarm.model: reference/model.md
      - flexarm.ocp: reference/ocp.md
      - flexarm.control: reference/control.md
      - flexarm.control.designs: reference/designs.md
      - flexarm.sim: reference/sim.md
      - flexarm.robustness: reference/robustness.md
      - flexarm.benchmark: reference/benchmark.md
      - flexarm.envs: reference/envs.md
      - flexarm.interop.envs: reference/interop_envs.md
      - flexarm.interop.suite: reference/interop_suite.md

"""What a user runs: the canonical problems' numbers (presets), the pipelines from a config to results,
config files, the files a run writes, the main job's report, and the command line. Imports nothing
heavy at package level, so that ``flexarm --version`` stays quick."""

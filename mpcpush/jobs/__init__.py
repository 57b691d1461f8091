"""Jobs: walk, push, compare, and the walkability checks; one harness (the closed loop,
progress, viewer) shared by the simulation jobs; the robot they simulate (``robot.py``: a
profile by name or TOML path and the numbers read off its model); typed summaries that record
every option and the package versions.

Import the job modules directly (``from mpcpush.jobs.push import PushOptions, run_push``): this
package does not import them, so planning-only users never load MuJoCo or placo.
"""

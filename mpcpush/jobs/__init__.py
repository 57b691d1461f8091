"""Jobs: walk, push (its options in ``push_options.py``), compare, render a run's video, and
the walkability checks; the robot they simulate (``robot.py``: a profile by name or TOML path
and the numbers read off its model); typed summaries that record every option and the package
versions (``metrics.py``, ``outcome.py``, ``provenance.py``). They run the closed loop of
:mod:`mpcpush.loop` and write through :mod:`mpcpush.output` and :mod:`mpcpush.files`.

Import the job modules directly (``from mpcpush.jobs.push import PushOptions, run_push``): this
package does not import them, so planning-only users never load MuJoCo or placo.
"""

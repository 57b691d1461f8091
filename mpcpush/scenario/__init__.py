"""The scenario contract: the plain types (:mod:`.types`), loading with defaults and units
(:mod:`.model`), the field checks (:mod:`.validation`, :mod:`.checks`) within the ranges of
:mod:`.limits`, the footstep timeline (:mod:`.gait`) and the footstep variables of planners that
move footsteps (:mod:`.footholds`).

Import the modules directly (``from mpcpush.scenario.model import load_scenario``); the public
names are also at the package root (``mpcpush.load_scenario``).
"""

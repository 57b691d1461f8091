"""The linear inverted pendulum (LIPM) of the paper: its rate, state, eq (6) and the DCM
(:mod:`.model`), the ZMP spline of eq (5) (:mod:`.spline`), support polygons (:mod:`.support`)
and the closed-form COG of every section (:mod:`.trajectory`).

Import the modules directly (``from mpcpush.lipm.model import omega``); the public names are
also at the package root (``mpcpush.omega``).
"""

"""Planning: the problem and plan types every planner shares (:mod:`.interface`), the planner
base class and its build cache (:mod:`.planner`), the checks of every plan (:mod:`.checks`) and
of a planner's options (:mod:`.options`), and the plan of a whole scenario with its replans
(:mod:`.scenario_plan`). The planners themselves are :mod:`mpcpush.solvers`.

Import the modules directly; the public names are also at the package root (``mpcpush.plan``).
"""

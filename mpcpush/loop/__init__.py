"""The closed loop of every simulation job (:mod:`.closed_loop`: measure, control, step, one log
row per control step) and its log (:mod:`.log`: the channels and their units)."""

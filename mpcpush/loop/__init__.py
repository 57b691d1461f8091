"""The closed loop of every simulation job (:mod:`.closed_loop`: measure, control, step, one log
row per control step), its log (:mod:`.log`: the channels and their units) and the measured
contact states (:mod:`.contacts`: the contact solver's sole and palm forces, the hook that
records them, loaded soles, single support, touchdowns)."""

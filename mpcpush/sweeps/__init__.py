"""Sweeps: many pushes or walks over a grid of options. The spec file (:mod:`.spec`), the
options of one case (:mod:`.options`), the engines that run the cases, local or on Ray
(:mod:`.engines`), and the run with its results table and figures (:mod:`.run`)."""

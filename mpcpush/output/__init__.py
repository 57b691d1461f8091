"""What a run leaves to look at: figures built from plain arrays (:mod:`.figures`), video
rendering and encoding (:mod:`.video`), and the recording of a run's video (:mod:`.recording`).
No job type is imported here: the jobs hand in arrays, summaries and sizes."""

"""The batch machinery the pipeline runs on, apart from the pipeline's steps.

One task per problem, seeded by its role and index (:mod:`.seeds`), run by a process pool or
Dask (:mod:`.pool`, :mod:`.executors`) with progress bars (:mod:`.progress`); every finished
task kept in a SQLite store as it finishes (:mod:`.store`), in a run directory that carries the
resolved config and its provenance and resumes after an interruption (:mod:`.run_directory`).
"""

"""The pipeline's steps, in the paper's order, on the batch machinery of :mod:`.batch`.

problem → calibrate → tighten → plan → certify → execute → evaluate:

- :mod:`.build`: the objects of a config (nominal model, planners, scores, problems);
  :mod:`.systems`: the true systems plans are executed on;
- :mod:`.calibration`: the calibration methods (``METHODS``: the paper's sup over plans, the
  deployment-matched method, ``auto``), on the shared problem-scoring step;
- :mod:`.evaluate`: one test problem tightened, planned, certified, executed and judged;
  :mod:`.runner`: every test problem of a run; :mod:`.experiment` and :mod:`.compare`: its two
  views; :mod:`.solve`: one problem;
- :mod:`.plan_export`, :mod:`.recorded`, :mod:`.recorded_calibration`, :mod:`.recorded_system`,
  :mod:`.plan_certificate`: a robot's recorded executions in place of a simulated true system;
- :mod:`.summary_text`, :mod:`.captions`: what the outputs say; :mod:`.train_nominal`: the
  learned nominal model.

:mod:`.batch` holds the machinery (seeds, pool and executors, progress, store, run
directory) and :mod:`.reproduction` the paper's reproduction (case studies, claims, figure,
report), both apart from the steps.
"""

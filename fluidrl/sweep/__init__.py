"""Selection and summaries over the jobs of a ``fluidrl sweep`` (Hydra multirun of train jobs).

- ``fluidrl.sweep.config.SweepConfig``: the ``sweep`` section of a sweep config (its name, the
  evaluation that ranks the controllers);
- ``fluidrl.sweep.select``: every finished controller evaluated on the scene's common reward, the
  settings ranked over seeds, the top ones evaluated again on fresh episodes, the best marked;
- ``fluidrl.sweep.summary``: the summary as CSV, JSON and a markdown table, every run's learning
  curve in one PNG and one Rerun recording.

The sweep's jobs are read from their ``result.json`` (``fluidrl.log.result``) alone.
"""

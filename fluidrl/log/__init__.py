"""Run logs as side channels: a Rerun recording per run and HDF5 files of named arrays.

- ``fluidrl.log.rerun_log.RerunLogger``: one ``.rrd`` recording per run, written atomically;
- ``fluidrl.log.hdf5.write_h5`` / ``read_h5``: named arrays and attributes, written atomically.

Anyone may import this package; it imports nothing else of fluidrl (``tests/test_layers.py``
checks). What to draw from a simulation or a scene lives beside it
(``fluidrl.solver.record.log_solver_frame``, ``fluidrl.scenes.record.log_scene_frame``) and
takes a logger as its argument. Nothing is re-exported here, so that a module needing only HDF5
does not pay for importing Rerun. (The package is not named ``logging``, which would shadow the
standard library.)
"""

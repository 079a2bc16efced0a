"""Batches: many runs of one scene from a manifest, in parallel and resumable.

A manifest is a TOML file; paths in it are relative to it::

    [batch]
    scene = "paper_robot.toml"          # required: the base scene
    description = "free text"
    trajectories = ["a.csv", "b.mcap"]  # optional sweep axis: CSV files or bags
    topic = "joint_trajectory"          # topic of bag trajectories

    [batch.set]                         # fixed overrides of every run (--set style)
    solver.dt = 2e-3

    [sweep]                             # key -> list of values: the cartesian product
    cable.length = [0.28, 0.32]
    material = [                        # a grouped axis: keys that change together
        { name = "paper", cable.youngs_modulus = 4.0e8, cable.shear_modulus = 2.0e8 },
        { name = "stiff", cable.youngs_modulus = 8.0e8, cable.shear_modulus = 4.0e8 },
    ]

    [[runs]]                            # explicit extra runs (batch.set applies, sweep not)
    name = "long"
    set = { cable.length = 0.35 }
    trajectory = "recorded.mcap"        # optional, with an optional topic

The batch is the sweep's product (the base scene alone if there is no ``[sweep]`` and no
``[[runs]]``), times ``batch.trajectories``, plus every ``[[runs]]``.  Overrides apply in
the order ``batch.set``, sweep axes, a run's ``set``.  Every key is validated on loading:
an unknown or ill-typed manifest or scene key is a ``ManifestError`` naming the key and the
file; a scene made invalid only by a combination of values (e.g. Poisson's ratio) or a bad
trajectory fails that run alone.

A run's identity is the SHA-256 of its resolved scene (the validated dict after overrides,
without ``_path``, files it names replaced by their contents' hash), the trajectory samples
passed in (bags) and the cable-sim version; ``DIR/runs/<run_id>/summary.json`` holds the
``run_job`` summary and a ``batch`` record, written atomically when the run ends.  A batch
re-run into the same folder skips every run whose record is there and rebuilds
``results.csv`` and ``results.json`` from all of them.
"""

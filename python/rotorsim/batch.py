"""Monte-Carlo flips (``rotorsim batch``) from Python, in this process or on a Ray cluster.

Both backends run the same Rust function for every (variation, controller) pair on the same
variations drawn from the seed, so the per-run figures are bit-identical to
``rotorsim batch --seed S`` (only the MPC solve times, wall-clock measurements, differ).
"""

import json
import os

from . import _rotorsim


def _world(world):
    from . import World

    return world if isinstance(world, World) else World.load(os.fspath(world))


def batch(
    world,
    runs=100,
    seed=1,
    *,
    backend="local",
    controllers=("mission", "clover"),
    estimator="ekf",
    condition="default",
    mismatch=None,
    gust_m_s=None,
    wind_m_s=None,
    vehicle=None,
    name=None,
    jobs=None,
    chunk_size=None,
    progress=None,
):
    """Runs ``runs`` seeded variations of ``world`` (a ``World`` or a world file) flown by
    each of ``controllers``; returns the report (a dict, as ``batch.json``: ``condition``,
    ``stats``, ``variations``, ``runs``) with the CLI's table under ``"table"``.

    What varies is ``rotorsim batch``'s: a standard ``condition`` (``default``, ``gust-4``,
    ``gust-6``, ``mismatch-20``) with, as its flags, ``mismatch`` (half-width, 0.1 = ±10 %),
    ``gust_m_s``, ``wind_m_s`` (world ENU, m/s), ``vehicle`` (a URDF flown instead of the
    world's) and ``name`` changed if given.

    ``backend="local"``: Rust threads in this process (``jobs``, default every core).
    ``backend="ray"``: the runs go to Ray tasks, ``chunk_size`` runs each (default: about four
    chunks per CPU of the cluster), on the cluster ``ray.init()`` finds (``RAY_ADDRESS`` for an
    existing one, a local one otherwise; call ``ray.init(...)`` yourself first to choose).
    ``progress(done, total)`` is called as runs finish. Ray is an optional dependency
    (``pip install ./python[ray]``).
    """
    world = _world(world)
    options = {
        "runs": int(runs),
        "seed": int(seed),
        "controllers": list(controllers),
        "estimator": estimator,
        "condition": condition,
        "mismatch": None if mismatch is None else float(mismatch),
        "gust_m_s": None if gust_m_s is None else float(gust_m_s),
        "wind_m_s": None if wind_m_s is None else [float(x) for x in wind_m_s],
        "vehicle": None if vehicle is None else os.fspath(vehicle),
        "name": name,
        "jobs": jobs,
    }
    if backend == "local":
        text, table = _rotorsim.batch_local(world, options, progress)
    elif backend == "ray":
        text, table = _ray_batch(world, options, chunk_size, progress)
    else:
        raise ValueError(f'backend = {backend!r}: expected "local" or "ray"')
    report = json.loads(text)
    report["table"] = table
    return report


def _run_chunk(world, options, jobs):
    """One Ray task: runs of the batch, in Rust, as JSON text."""
    return _rotorsim.batch_run_chunk(world, options, jobs)


def _ray_batch(world, options, chunk_size, progress):
    try:
        import ray
    except ImportError as e:
        raise ImportError('backend="ray" needs Ray: pip install "./python[ray]" (or pip install ray)') from e
    if not ray.is_initialized():
        ray.init()
    jobs = _rotorsim.batch_variations(world, options)
    if chunk_size is None:
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        chunk_size = max(1, len(jobs) // (4 * cpus))
    # Each task runs its chunk on one core.
    task_options = dict(options, jobs=1)
    remote = ray.remote(num_cpus=1)(_run_chunk)
    world_ref = ray.put(world)
    pending = [
        remote.remote(world_ref, task_options, jobs[i : i + chunk_size]) for i in range(0, len(jobs), chunk_size)
    ]
    results = []
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        for ref in done:
            results.extend(ray.get(ref))
        if progress is not None:
            progress(len(results), len(jobs))
    return _rotorsim.batch_report(world, options, results)

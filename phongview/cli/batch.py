"""``phongview batch``: its flags' own words, and the typed options for the batch engine
(``phongview.batch.run``), which parses nothing."""

from __future__ import annotations

import argparse
from typing import Any

from phongview.batch.run import BatchOptions, BatchSetupError, run_batch
from phongview.cli.flags import scene_options
from phongview.cli.messages import EXIT_ERROR, print_error
from phongview.errors import UsageError

#: What batch says of the shared flags in its own words (``flags.add_flags``).
BATCH_OWN: dict[str, dict[str, Any]] = {
    "output": {"required": True, "metavar": "OUT_DIR",
               "help": "OUT_DIR/<id>/<view>.png, cameras.json, transforms.json; index.jsonl"},
    "scene": {"help": "a scene file whose settings every item gets (not its mesh)"},
    "elevation": {"default": 20.0, "help": "the ring's elevation (20; -89 to 89)"},
}


def batch_options(args: argparse.Namespace) -> BatchOptions:
    return BatchOptions(
        inputs=tuple(args.inputs), output=args.output, scene=scene_options(args),
        views=args.views, orbit=args.orbit, elevation=args.elevation, seed=args.seed,
        workers=args.workers, max_items_per_worker=args.max_items_per_worker,
        timeout=args.timeout, aov=args.aov, overwrite=args.overwrite, ray=args.ray,
        gpus_per_actor=args.gpus_per_actor, device=args.device)


def cmd_batch(args: argparse.Namespace) -> int:
    if args.show == "all":
        print_error(UsageError("--show all writes each term beside the image: it is for "
                               "phongview render (give batch one term)"))
        return 2
    try:
        ok = run_batch(batch_options(args))
    except BatchSetupError as exc:  # what the command line asked for: a usage error
        print_error(exc)
        return 2
    return 0 if ok else EXIT_ERROR

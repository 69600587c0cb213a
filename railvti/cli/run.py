"""``railvti run``: one vehicle passage; writes summary, histories, spectra and figures."""

from __future__ import annotations

import argparse
import dataclasses

from ..choices import MODEL_KINDS
from ._common import (
    add_case_options,
    add_config_options,
    add_model_option,
    add_track3d_options,
    case_overrides,
    config_from_args,
    non_negative,
    non_negative_int,
)
from ._outdir import add_out_option, check_out, output_folder

#: the options that say how and where to run, not what: every other option sets the
#: configuration (with --resume, those given must give the checkpoint's)
_RUN_OPTIONS = {
    "help",
    "out",
    "overwrite",
    "resume",
    "checkpoint_every",
    "checkpoint_seconds",
    "no_checkpoint",
    "no_plots",
    "quiet",
}

__all__ = ["register", "run"]


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "run",
        help="simulate a vehicle passage",
        description="Simulate one vehicle passage and write summary.json, history.csv, "
        "spectra.csv and PNG figures to --out. A run is checkpointed on Ctrl-C or SIGTERM "
        "(and every minute on the 3D track); --resume DIR finishes a stopped run.",
    )
    add_config_options(p)
    add_model_option(p)
    p.add_argument(
        "--vehicle",
        choices=MODEL_KINDS,
        help="vehicle apart from --model: 2d the 1/8 cars, 3d the 27-DOF vehicle",
    )
    p.add_argument(
        "--track",
        choices=MODEL_KINDS,
        help="track apart from --model: 2d (one under each rail for the 3d vehicle) or 3d",
    )
    add_track3d_options(p)
    add_case_options(p, smooth=True)
    p.add_argument("--seed", type=non_negative_int, help="override the irregularity seed")
    add_out_option(p, required=False, help="output directory (or --resume)")
    p.add_argument(
        "--resume",
        metavar="DIR",
        help="finish the stopped run whose --out was DIR, from its checkpoint "
        "(options, if any, must give the same configuration)",
    )
    p.add_argument(
        "--checkpoint-every",
        type=non_negative_int,
        metavar="N",
        help="write a checkpoint every N steps (default 0: off)",
    )
    p.add_argument(
        "--checkpoint-seconds",
        type=non_negative,
        metavar="S",
        help="write a checkpoint every S s of wall time (default: every minute on "
        "the 3D track, off on the 2D track; 0: off)",
    )
    p.add_argument(
        "--no-checkpoint",
        action="store_true",
        help="no checkpoint at all, not even on Ctrl-C (a stopped run is lost)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument(
        "--vtk-every",
        type=non_negative_int,
        metavar="N",
        help="write the track's displacement to track.pvd every N steps",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(_config_options=tuple(a.dest for a in p._actions if a.dest not in _RUN_OPTIONS))
    return p


def run(args) -> int:
    from ..errors import ConfigError

    if (args.out is None) == (args.resume is None):
        raise ConfigError("give --out DIR for a new run, or --resume DIR to finish a stopped one")
    out = args.out or args.resume
    # before the imports: a bad --out, or nothing to resume, fails at once
    check_out(out, args.overwrite, resume=args.resume is not None)
    from ..analysis.transient import resume, simulate
    from ..checkpoint import Checkpointing, checkpoint_header, default_checkpointing
    from ..config import RunConfig
    from ..model import build_model
    from ._outdir import partial_runs

    # the stopped run's configuration and checkpointing (with --resume)
    header = checkpoint_header(partial_runs(out)[0]) if args.resume else None
    # an option given (a store_true one as True) sets the configuration: laid over the
    # stopped run's (or --config), it must give the stopped run's again
    given = [
        k
        for k in args._config_options
        if getattr(args, k) is not None and getattr(args, k) is not False
    ]
    base = (
        RunConfig.from_mapping(header["config"]) if header is not None and not args.config else None
    )
    cfg = _config(args, base) if args.resume is None or given else None
    if cfg is not None and args.resume is None:
        before = default_checkpointing(cfg)
    else:  # an unreadable header: resume() says what is wrong with the checkpoint
        try:
            before = Checkpointing(**header["policy"]) if header else Checkpointing()
        except (TypeError, KeyError, ValueError):
            before = Checkpointing()
    # the last step's checkpoint is kept until the outputs are written and in place
    # (output_folder removes it): a kill while the figures are drawn loses nothing
    if args.no_checkpoint:
        if args.checkpoint_every or args.checkpoint_seconds:
            raise ConfigError(
                "--no-checkpoint: not with --checkpoint-every or --checkpoint-seconds"
            )
        policy = Checkpointing.off()
    else:  # the options given replace what they say, the rest stays the default's
        steps, seconds = args.checkpoint_every, args.checkpoint_seconds
        policy = dataclasses.replace(
            before,
            keep_final=True,
            every_steps=before.every_steps if steps is None else steps,
            every_seconds=before.every_seconds if seconds is None else seconds,
        )
    with output_folder(out, args.overwrite, resume=args.resume is not None) as folder:
        if cfg is not None and args.resume is None:
            result = simulate(
                build_model(cfg), out=folder.path, progress=not args.quiet, checkpointing=policy
            )
        else:
            result = resume(folder.path, config=cfg, progress=not args.quiet, checkpointing=policy)
        paths = [folder.shown(p) for p in result.to_dir(folder.path, plots=not args.no_plots)]
    cfg = RunConfig.from_mapping(result.config)
    s = result.summary()
    pad = s["pad_force_daf_max"]
    print(
        f"{cfg.vehicle_kind.value} vehicle on the {cfg.track_kind.value} track, "
        f"{cfg.speed_kmh:g} km/h, {cfg.irregularity}: "
        f"{s['dofs']} DOFs, {s['steps']} steps in {s['runtime_s']:.2f} s; "
        f"contact-force DAF {s['contact_force_daf_max']:.3f}"
        + ("" if pad is None else f", railpad DAF {pad:.3f}")
    )
    for p in paths:
        print(f"  wrote {p}")
    return 0


def _config(args, base=None):
    """The configuration the options give, over ``base`` (default: --config's, or the
    preset's)."""
    from ..config import ModelKind

    over = case_overrides(args)
    if args.vehicle:
        over["vehicle_model"] = ModelKind(args.vehicle)
    if args.track:
        over["track_model"] = ModelKind(args.track)
    if args.seed is not None:
        over["seed"] = args.seed
    cfg = config_from_args(args, base, **over)
    if args.vtk_every is not None:
        cfg = cfg.replace(output=dataclasses.replace(cfg.output, vtk_every=args.vtk_every))
    return cfg

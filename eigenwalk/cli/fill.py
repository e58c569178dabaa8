"""``eigenwalk fill``: fill the gaps of motion-capture files from their functional PCA."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..errors import InputError
from ._args import bars, counted, note, require_output_folders
from .learn import add_model_arguments, read_inputs

__all__ = ["NAME", "HELP", "add_arguments", "run"]

NAME = "fill"
HELP = ("fill missing joint angles of cyclic motion files (AMC/BVH/CSV/NPZ) from the "
        "functional PCA of their cycles; writes one CSV or NPZ per input")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``eigenwalk fill``: the shared ones, ``--out``, ``--format``
    and ``--blend``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The ``fill`` subparser.
    """
    add_model_arguments(parser)
    parser.add_argument("--out", required=True, default=argparse.SUPPRESS, metavar="DIR",
                        help="folder for the filled sequences (created; never one where "
                             "they would overwrite their inputs)")
    parser.add_argument("--format", choices=("csv", "npz"), default="csv",
                        help="file format of the filled sequences (angles in radians, "
                             "root translation in metres)")
    parser.add_argument("--blend", choices=("linear", "none"), default="linear",
                        help="linear: join each filled gap to its observed ends by adding the "
                             "end residuals interpolated across the gap; none: model values "
                             "only")


def run(args: argparse.Namespace) -> int:
    """Fill the gaps of the motion files and write one filled file per input.

    Parameters
    ----------
    args : argparse.Namespace
        Input paths, the ``--out`` folder, ``--format``, ``--blend`` and the options
        shared with ``learn``.

    Returns
    -------
    int
        Exit status 0 (errors are raised, as everywhere in the command line).
    """
    from ..io import save_npz, write_csv
    from ..learn import fill_missing

    # The outputs are checked before the fit, which a bad --out would otherwise waste.
    require_output_folders(out=args.out)
    seqs = read_inputs(args, NAME, output_folders=[args.out])[0]
    out = Path(args.out)
    names = [Path(s.source).stem if s.source else f"sequence_{i:03d}"
             for i, s in enumerate(seqs)]
    if len(set(names)) != len(names):
        repeated = sorted({n for n in names if names.count(n) > 1})
        raise InputError(f"several inputs share the file name(s) {repeated}; their outputs "
                         f"would overwrite each other in {out}")
    targets = [out / f"{name}.{args.format}" for name in names]
    sources = {Path(s.source).resolve() for s in seqs if s.source}
    overwritten = [str(t) for t in targets if t.resolve() in sources]
    if overwritten:
        raise InputError(f"--out {str(out)!r} would overwrite the input(s) {overwritten} "
                         f"with their filled copies; give another folder")
    out.mkdir(parents=True, exist_ok=True)
    filled = fill_missing(seqs, args.components, args.periods, columns=args.columns,
                          blend=args.blend, max_iter=args.max_iter, quiet=bars(args))
    total = 0
    for target, before, after in zip(targets, seqs, filled):
        if args.format == "csv":
            write_csv(target, after)
        else:
            save_npz(target, after)
        count = int(np.isnan(before.angles).sum() - np.isnan(after.angles).sum())
        total += count
        left = int(np.isnan(after.angles).sum())
        rest = (f", {counted(left, 'entry', 'entries')} left missing in columns the model "
                f"leaves out (see --columns)" if left else "")
        print(f"{target}: filled {counted(count, 'entry', 'entries')}{rest}")
    print(f"filled {counted(total, 'entry', 'entries')} in {counted(len(filled), 'sequence')}")
    if total == 0 and args.missing_value is None and any(
            s.source and s.source.lower().endswith(".amc") for s in seqs):
        # CMU's AMC files mark an occluded angle with 0, which is read as a value
        note(NAME, "nothing was missing; AMC files write occluded angles as 0 (CMU's "
                   "convention): give --missing-value 0 to fill those")
    return 0

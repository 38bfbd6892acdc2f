"""The ``kcrig view`` command: the picture of the car on the rig at a sample of a result file, or an
animation of the whole test.

Registered by :mod:`kcengine.cli`; matplotlib is imported only when the command runs, so that
``kcrig --help`` stays fast.
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_view_parser"]


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0.0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def _stride(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number of samples >= 1, got {text!r}")
    return value


def _cmd_view(args: argparse.Namespace) -> int:
    from ..results.files import load
    from .files import ANIMATION_SUFFIXES, write_animation, write_picture
    from .geometry import sample_at

    result = load(args.result)
    output = args.output if args.output is not None else args.result.with_name(args.result.stem + "_view.png")
    if output.suffix.lower() in ANIMATION_SUFFIXES:
        if args.sample is not None or args.time is not None:
            print("kcrig view: --sample/--time ignored: an animation shows the whole test")
        written = write_animation(result, output, exaggerate=args.exaggerate, stride=args.stride, fps=args.fps)
        print(f"view: animation of {args.result} (motion x {args.exaggerate:g}) -> {written}")
        return 0
    k = sample_at(result, args.sample, args.time)
    written = write_picture(result, output, sample=k, exaggerate=args.exaggerate)
    print(f"view: {args.result} sample {k} (t = {result.time[k]:.6g} s, motion x {args.exaggerate:g}) -> {written}")
    return 0


def add_view_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``view`` to the CLI's subcommands."""
    view = sub.add_parser(
        "view", help="draw the car on the rig from a result recorded with --geometry (picture or animation)",
        description="The car on the rig at one sample of a result file (front, side, top and 3-D views: table, "
                    "pads, wheels, suspension links at their hardpoints, bushings, springs, anti-roll bar), or an "
                    "animation of the whole test (GIF, or MP4 when ffmpeg is installed). The result must carry "
                    "the geometry channels: run it with 'kcrig run --geometry' or geometry=True.")
    view.add_argument("result", type=Path, help="a result file (csv, xml, mat, mf4) recorded with the geometry channels")
    at = view.add_mutually_exclusive_group()
    at.add_argument("--sample", type=int, default=None, metavar="K",
                    help="the sample to draw (0 first, -1 last; default: the set-up sample)")
    at.add_argument("--time", type=float, default=None, metavar="T", help="draw the sample nearest T seconds")
    view.add_argument("--exaggerate", type=_positive, default=1.0, metavar="F",
                      help="scale every motion from the set-up position by F (default: 1, true size)")
    view.add_argument("-o", "--output", type=Path, default=None, metavar="OUT",
                      help="out.png, out.pdf or out.svg (a picture), out.gif or out.mp4 (an animation); "
                           "default: RESULT_view.png next to the result")
    view.add_argument("--stride", type=_stride, default=None, metavar="N",
                      help="animation: every N-th sample (default: about 100 frames)")
    view.add_argument("--fps", type=_positive, default=10.0, help="animation: frames per second (default: 10)")
    view.set_defaults(func=_cmd_view)

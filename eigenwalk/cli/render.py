"""``eigenwalk render``: a synthetic walking video with its ground truth."""

from __future__ import annotations

import argparse
import re
import reprlib
import time
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io.amc import CMU_FPS
from ._args import (bars, checked_video_output, finite_float, make_folders, nonnegative_int,
                    note, positive_float, positive_int, require_distinct, require_folders,
                    require_suffix, seed, written)

__all__ = ["NAME", "HELP", "add_arguments", "run", "parse_size"]

NAME = "render"
HELP = ("render a video of the cylinder body walking (a CMU AMC motion or a sample of a "
        "learned prior) over a background, with a ground-truth JSON")

#: Walking direction of a --prior walk when not given, degrees about the vertical (+x).
DEFAULT_HEADING = 90.0


def parse_size(text: str) -> tuple[int, int]:
    """``"640x480"`` -> (640, 480); an InputError for anything else.

    Parameters
    ----------
    text : str
        ``WIDTHxHEIGHT`` in pixels, at most :data:`~eigenwalk.render.MOST_PIXELS` in all.
    """
    from ..render import check_frame_size

    # (at most 18 digits: int() refuses a text of thousands)
    match = re.fullmatch(r"\s*(\d{1,18})\s*[xX]\s*(\d{1,18})\s*", str(text))
    if not match or int(match.group(1)) < 1 or int(match.group(2)) < 1:
        raise InputError(f"--size must look like WIDTHxHEIGHT in pixels (e.g. 640x480), "
                         f"got {reprlib.repr(text)}")
    return check_frame_size((int(match.group(1)), int(match.group(2))), "--size")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options of ``eigenwalk render``."""
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--motion", metavar="MOTION.amc",
                        help="CMU AMC motion (its subject's ASF is read from the same folder "
                             "unless --skeleton is given); root position and rotation drive "
                             "the walk")
    source.add_argument("--prior", metavar="PRIOR.npz",
                        help="prior from 'eigenwalk learn': one walk is sampled from it and "
                             "moved along --heading at the prior's stride length per cycle "
                             "(1.3 m/s, with a note, for a prior learned without root "
                             "translation, which has none)")
    # --asf was this option's first name; scripts still pass it
    parser.add_argument("--skeleton", "--asf", dest="skeleton", metavar="SKELETON.asf",
                        help="ASF skeleton for the body; --asf is an alias (default: the "
                             "AMC's subject skeleton with --motion, the default adult body "
                             "with --prior)")
    parser.add_argument("--background", metavar="IMG",
                        help="background photograph, scaled to cover the frame and cropped "
                             "(default: a procedural cluttered background)")
    parser.add_argument("--camera", metavar="CAM.json",
                        help="camera JSON (Camera.save) (default: a fixed camera beside the "
                             "walk that sees all of it)")
    parser.add_argument("--save-camera", metavar="CAM.json",
                        help="also write the camera used to this file")
    parser.add_argument("--fps", type=positive_float, default=None, metavar="HZ",
                        help="frame rate of the --motion capture (frames/s), which an AMC "
                             "file does not state; the video's is it divided by --step "
                             f"(default: {CMU_FPS:g}, CMU's)")
    parser.add_argument("--frames", type=positive_int, default=None, metavar="N",
                        help="number of video frames, >= 1 (default: the whole motion; 240 "
                             "with --prior)")
    parser.add_argument("--start", type=nonnegative_int, default=0, metavar="FRAME",
                        help="first motion frame (row) shown")
    parser.add_argument("--step", type=positive_int, default=1, metavar="K",
                        help="motion frames per video frame (4 turns 120 fps capture into "
                             "30 fps video)")
    parser.add_argument("--size", default=None, metavar="WxH",
                        help="frame size WIDTHxHEIGHT in pixels, both even (video encoders "
                             "round odd sizes down) (default: 640x480, or the size of "
                             "--camera, which it must match)")
    parser.add_argument("--focal", type=float, default=None, metavar="PIXELS",
                        help="focal length in pixels of the default camera (default: 1.25 x "
                             "the width)")
    # (checked finite here: inf % 360 is NaN, reported as the library's 'heading')
    parser.add_argument("--heading", type=finite_float, default=None, metavar="DEGREES",
                        help="walking direction with --prior, degrees about the vertical "
                             "(0 walks towards +z, 90 towards +x, wrapped into 0-360) "
                             f"(default: {DEFAULT_HEADING:g})")
    parser.add_argument("--noise", type=float, default=2.0, metavar="SD",
                        help="sensor noise standard deviation, grey levels")
    parser.add_argument("--blur", type=float, default=0.6, metavar="SD",
                        help="Gaussian blur standard deviation, pixels (0: none)")
    parser.add_argument("--shading", type=float, default=0.4, metavar="W",
                        help="weight in [0, 1] of Lambertian shading (0: flat limbs)")
    parser.add_argument("--colour", action="store_true", help="write colour (RGB) frames")
    parser.add_argument("--codec", default=None, metavar="FOURCC",
                        help="video FourCC (default: mp4v for .mp4 and .m4v, VP80 for .webm "
                             "and .ogv, FLV1 for .flv, MJPG for .avi, .mov and .mkv; FFV1 in "
                             ".avi is lossless)")
    parser.add_argument("--seed", type=seed, default=0, help="random seed")
    parser.add_argument("--out", required=True, metavar="VIDEO.avi",
                        help="output video (.avi, .mp4, .m4v, .mov, .mkv, .webm, .flv or .ogv)")
    parser.add_argument("--truth", required=True, metavar="TRUTH.json",
                        help="output ground truth (angles, root, markers 3D/2D, visibility, "
                             "camera)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Render the video and write the files; returns the exit status."""
    from ..body import Body, Camera
    from ..render import (DEFAULT_WALKING_SPEED, ROOT_TRANSLATION, camera_for_walk,
                          has_stride, render_walk, walk_from_prior)

    # Everything that would make the files unwritable is refused before the render.
    require_folders(out=args.out, truth=args.truth, save_camera=args.save_camera)
    # --save-camera may name --camera: the same camera is written back
    same = args.save_camera is not None and args.camera is not None and \
        Path(args.save_camera).resolve() == Path(args.camera).resolve()
    require_distinct(dict(motion=args.motion, prior=args.prior, skeleton=args.skeleton,
                          background=args.background, camera=None if same else args.camera),
                     dict(out=args.out, truth=args.truth, save_camera=args.save_camera))
    require_suffix(".json", truth=args.truth, save_camera=args.save_camera)
    size = None if args.size is None else parse_size(args.size)
    rng = np.random.default_rng(args.seed)
    if args.motion is not None and args.heading is not None:
        raise InputError("--heading sets the direction of a --prior walk; a --motion walk "
                         "goes where its capture went")
    if args.prior is not None and args.fps is not None:
        raise InputError("--fps is the frame rate of a --motion capture; a --prior walk "
                         "has the prior's")
    rate = {} if args.fps is None else {"fps": args.fps}
    if args.motion is not None:
        from ..io import read_amc
        from ..io.amc import skeleton_beside

        path = Path(args.motion)
        if path.suffix.lower() != ".amc":
            raise InputError(f"--motion must be a CMU .amc file, got {str(path)!r}")
        if not path.is_file():
            raise InputError(f"--motion file {str(path)!r} does not exist")
        if args.skeleton is not None:
            from ..io import read_asf

            skeleton = read_asf(args.skeleton)
            motion = read_amc(path, skeleton, **rate)
            body = Body.from_asf(skeleton)
        else:
            match = re.match(r"(\d+)_", path.name)
            asf = skeleton_beside(path, match.group(1)) if match else None
            if asf is None or not asf.is_file():
                raise InputError(f"no skeleton {str(asf) if asf else 'SS.asf'!r} beside "
                                 f"{str(path)!r}; give --skeleton")
            motion = read_amc(path, **rate)
            body = Body.from_asf(asf)
        shown = (args.start, args.step)
    else:
        from ..prior import CyclicPrior

        prior = CyclicPrior.load(args.prior)
        if not has_stride(prior):
            note(NAME, f"{args.prior} has no stride length (its data had no root "
                       f"translation): the walk moves at {DEFAULT_WALKING_SPEED:g} m/s")
        body = Body.from_asf(args.skeleton) if args.skeleton is not None else Body.default()
        heading = DEFAULT_HEADING if args.heading is None else args.heading
        # only the frames shown: every row up to the last took some 3.6 kB (--start
        # 100000000 was killed for its memory)
        motion = walk_from_prior(prior, body, 240 if args.frames is None else args.frames,
                                 rng, heading=np.radians(heading % 360.0),
                                 first_frame=args.start, step=args.step)
        shown = (0, 1)
    if args.camera is not None:
        if args.focal is not None:
            raise InputError("--focal sets the default camera's focal length; the camera of "
                             f"--camera {args.camera} has its own (edit its K instead)")
        camera = Camera.load(args.camera)
        if size is not None and camera.size != size:
            raise InputError(f"--size {size[0]}x{size[1]} differs from the camera's "
                             f"{camera.size[0]}x{camera.size[1]} in {args.camera}")
    else:
        first, step = shown
        rows = slice(first, None if args.frames is None else first + args.frames * step, step)
        translation = motion.select(list(ROOT_TRANSLATION)).angles[rows]
        if len(translation) == 0:
            raise InputError(f"--start {args.start} is beyond the motion's "
                             f"{motion.n_frames} frames")
        camera = camera_for_walk(translation, size=size or (640, 480), focal=args.focal)
    # (its folder made below, require_folders having checked that it can be)
    checked_video_output("out", args.out, camera.size, args.codec, motion.fps / shown[1],
                         make_folder=True)
    make_folders(args.out, args.truth, args.save_camera)
    began = time.perf_counter()
    rendering = render_walk(motion, body, camera, background=args.background, rng=rng,
                            frames=args.frames, start=shown[0], step=shown[1],
                            noise=args.noise, blur=args.blur, shading=args.shading,
                            colour=args.colour, quiet=bars(args))
    elapsed = time.perf_counter() - began
    if args.prior is not None:
        # the prior's walk holds the frames shown only: their numbers are the walk's
        import dataclasses

        numbers = args.start + args.step * rendering.truth.frame_numbers
        rendering = dataclasses.replace(
            rendering, truth=dataclasses.replace(rendering.truth, frame_numbers=numbers),
            metadata={**rendering.metadata, "start": args.start, "step": args.step})
    rendering.metadata["seed"] = args.seed
    rendering.save(args.out, args.truth, codec=args.codec)
    if args.save_camera:
        camera.save(args.save_camera)
    n = rendering.truth.n_frames
    # the summary stays with --quiet, which silences the progress bar only (as for learn
    # and track)
    print(f"rendered {n} frames of {camera.size[0]}x{camera.size[1]} in {elapsed:.1f} s "
          f"({n / elapsed:.0f} frames/s); {written(args.out, args.truth, args.save_camera)}")
    return 0

"""``naomi camera preview``: check the camera set-up before a session.

Runs the camera skeleton source's own path (OpenCV → BlazePose → the contract's 15
joints) without a daemon and writes what it sees: ``-o preview.png`` the image after
``--seconds`` (default 1 s, so the tracker has settled), ``-o preview.gif`` every image
of ``--seconds`` (default 3 s). The picture shows the landmarks, the 15 joints (the
child's left in orange, right in blue) and whether the whole body is in view, or what to
change (step back, raise the camera, …); the same verdict is printed as one line.

The source is the configuration's ``skeleton`` section when it is a camera, else
device 0; ``--device``, ``--path`` or ``--url`` choose another, ``--mirrored`` says the
images are mirror images.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from adapters.base import NaomiError
from app.commands.common import config_from_args

NAME = "camera"
HELP = "camera tools: `preview` draws what the camera skeleton source sees to a PNG or GIF"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from app.commands.movements import _common_options

    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    sp = sub.add_parser(
        "preview",
        help="draw the landmarks, the 15 joints and whether the body is fully in view",
        description=__doc__,
        parents=[_common_options()],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    src = sp.add_mutually_exclusive_group()
    src.add_argument("--device", type=int, default=None, help="webcam index (e.g. 0)")
    src.add_argument("--path", default=None, help="a video file")
    src.add_argument("--url", default=None, help="a stream URL that OpenCV opens")
    sp.add_argument("--mirrored", action="store_true", default=None, help="mirror images")
    sp.add_argument("-o", "--output", required=True, help="preview.png or preview.gif")
    sp.add_argument(
        "--seconds", type=float, default=None, help="how long to look (1 s for PNG, 3 s for GIF)"
    )
    sp.add_argument("--fps", type=float, default=10.0, help="GIF: images per second kept")


def run(args: argparse.Namespace) -> int:
    cfg = config_from_args(args)
    from adapters.skeleton.camera import CameraSettings

    out = Path(args.output)
    gif = out.suffix.lower() == ".gif"
    if out.suffix.lower() not in (".png", ".jpg", ".jpeg", ".gif"):
        raise NaomiError(f"-o {out}: the preview must be a .png, .jpg or .gif file")
    seconds = args.seconds if args.seconds is not None else (3.0 if gif else 1.0)
    if not 0 < seconds <= 60:
        raise NaomiError(f"--seconds must be in (0, 60], got {seconds}")
    if not 0 < args.fps <= 30:
        raise NaomiError(f"--fps must be in (0, 30], got {args.fps}")
    base = cfg.skeleton if isinstance(cfg.skeleton, CameraSettings) else CameraSettings()
    update: dict[str, object] = {"realtime": False, "loop": False}
    if args.device is not None or args.path is not None or args.url is not None:
        update.update(device=args.device, path=args.path, url=args.url)
    elif base.path is not None:
        update["path"] = str(cfg.resolve(base.path))
    if args.mirrored is not None:
        update["mirrored"] = True
    settings = CameraSettings.model_validate({**base.model_dump(), **update})
    from app.camera_preview import capture, save

    every = 1
    if gif:
        every = max(1, round(30.0 / args.fps))
    shots = capture(settings, seconds, every=every)
    if not shots:
        raise NaomiError(f"{settings.source}: no image arrived")
    if not gif:
        shots = shots[-1:]
    try:
        save(shots, out, fps=args.fps)
    except OSError as err:
        raise NaomiError(f"{out}: cannot write ({err})") from err
    last = shots[-1]
    print(
        f"{last.advice} ({last.joints}/15 joints; {settings.source}; "
        f"{len(shots)} image{'s' * (len(shots) != 1)} to {out})",
        file=sys.stdout,
    )
    return 0

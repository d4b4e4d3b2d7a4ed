"""The `fpps` command of the Python package: the C++ tool, built into the wheel, with every verb and
flag it has. A recording (ROS 1/2 bag, MCAP) given to `fpps odometry`, `fpps map` or `fpps localize`
is decoded here and handed to the tool as a frame stream on its standard input; everything else goes
to the tool unchanged."""
import os
import pathlib
import subprocess
import sys
from typing import List, Optional

from ._fpps import IoError
from .frame_stream import write_frame, write_header
from .recording import Recording, is_recording

_SEQUENCE_VERBS = ("odometry", "map", "localize")  # the verbs whose input is a sequence of scans
# Flags whose value is a file beside the input (written, or a map, pose or prior read), never the input.
_FILE_FLAGS = ("--poses", "--tum", "--csv", "--out", "--map", "--init", "--prior")


def engine() -> str:
    """The C++ tool inside the installed package."""
    return str(pathlib.Path(__file__).resolve().parent / "bin" / "fpps")


def _recording_argument(args: List[str]) -> Optional[int]:
    for i, a in enumerate(args[1:], start=1):
        if not a.startswith("-") and args[i - 1] not in _FILE_FLAGS and is_recording(a):
            return i
    return None


def _topic(args: List[str]) -> Optional[str]:
    for i, a in enumerate(args):
        if a == "--topic" and i + 1 < len(args):
            return args[i + 1]
        if a.startswith("--topic="):
            return a.split("=", 1)[1]
    return None


def _stream(tool: str, args: List[str], at: int) -> int:
    path = args[at]
    with Recording(path, _topic(args), extras=False) as rec:
        child = subprocess.Popen([tool, *args[:at], "-", *args[at + 1:]], stdin=subprocess.PIPE)
        try:
            write_header(child.stdin, rec.count, pathlib.Path(path).name)
            for scan in rec:
                write_frame(child.stdin, scan.stamp_ns, scan.points, scan.times)
            child.stdin.close()
        except BrokenPipeError:  # the tool stopped reading: its own message and exit code say why
            pass
        except BaseException:
            child.kill()
            child.wait()
            raise
        return child.wait()


def main(argv: Optional[List[str]] = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    tool = engine()
    if not os.access(tool, os.X_OK):
        print(f"fpps: the C++ tool is missing from this installation ({tool})", file=sys.stderr)
        return 1
    at = _recording_argument(args) if args and args[0] in _SEQUENCE_VERBS else None
    if at is None:
        os.execv(tool, ["fpps", *args])  # argv[0] names the command in usage lines
    try:
        return _stream(tool, args, at)
    except IoError as err:
        print(err if str(err).startswith("fpps: ") else f"fpps: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())

"""The ``phongview`` command: ``render`` (headless images), ``view`` (window), ``bench``.

Every error a user can cause is one line, ``phongview: error: ...``, and a non-zero exit.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import signal
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from phongview.cli.batch import BATCH_OWN, cmd_batch
from phongview.cli.commands import cmd_bench, cmd_probe, cmd_render, cmd_view
from phongview.cli.flags import SCENE_FLAGS, add_flags
from phongview.cli.messages import (
    EXIT_ERROR,
    Stopped,
    print_error,
    say,
    setup_logging,
    shortened,
    signals_handled,
)
from phongview.errors import PhongviewError, UsageError
from phongview.report import end_now

DESCRIPTION = "Phong-lit triangle meshes: render them headless, or look at them in a window."


class _Parser(argparse.ArgumentParser):
    """argparse with our one-line error format (no usage block: that is ``--help``), and the
    nearest subcommand or flag suggested for a mistyped one (argparse does this from Python
    3.14)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # Values that begin with "-" and are no flag: an axis (--up -Z) and numbers with
        # commas (--background -1,0,0), as argparse already takes -2 (it had said "expected
        # one argument"). No flag of ours is a dash and one letter of X, Y, Z.
        self._negative_number_matcher = re.compile(
            r"^-([XYZxyz]|[\d.][\d.,eE+-]*|inf|infinity|nan)$", re.IGNORECASE)  # -inf too

    def error(self, message: str) -> None:  # type: ignore[override]
        say(f"phongview: error: {message}{self._suggestion(message)} (see {self.prog} "
            "--help)")
        sys.exit(2)

    def _suggestion(self, message: str) -> str:
        if "invalid choice: " in message:  # a subcommand: "invalid choice: 'rendr' (choose..."
            wrong = message.split("invalid choice: ", 1)[1].split(" ", 1)[0].strip("'")
            known = [c for a in self._actions if a.choices for c in a.choices]
        elif message.startswith("unrecognized arguments: "):
            # ``main`` has the subcommand's own parser report it: its flags, not the others'.
            wrong = message.removeprefix("unrecognized arguments: ").split()[0].split("=")[0]
            known = [o for a in self._actions for o in a.option_strings]
            elsewhere = [name for name, p in self.siblings.items() if p is not self
                         and any(wrong in a.option_strings for a in p._actions)]
            if wrong.startswith("-") and elsewhere:
                return f" ({wrong} is an option of phongview {' and '.join(elsewhere)})"
        else:
            return ""
        import difflib  # only for a mistake: not on every start

        near = difflib.get_close_matches(wrong, [k for k in known if k != wrong], n=1)
        return f" (did you mean {near[0]!r}?)" if near else ""

    #: The subcommands' parsers by name (``build_parser`` gives each of them the set).
    siblings: dict[str, argparse.ArgumentParser] = {}  # noqa: RUF012 - replaced per parser


class _Version(argparse.Action):
    """``--version``: the installed package's version (read only when asked: importing
    importlib.metadata costs a one-shot render about 15 ms)."""

    def __call__(self, parser: argparse.ArgumentParser, *args: object) -> None:
        from importlib.metadata import PackageNotFoundError, version

        try:
            text = version("phongview")
        except PackageNotFoundError:  # a checkout on sys.path, not installed
            text = "(not installed)"
        print(f"phongview {text}")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="phongview", description=DESCRIPTION)
    parser.add_argument("-V", "--version", action=_Version, nargs=0, help="print the version")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    render = sub.add_parser("render", help="render a scene or mesh to an image, headless")
    add_flags(render, *SCENE_FLAGS, "terms", "compare", "output")
    motion = render.add_argument_group("clips (a turntable or a camera path)")
    add_flags(motion, "turntable", "duration", "turns", "fps", "elevation", "path", "dither",
              "cameras_out")
    probe = sub.add_parser("probe", help="the Phong model at one pixel: the point, N, V, each "
                           "light's L, R, dot products and terms, from the float64 reference")
    add_flags(probe, *SCENE_FLAGS, "pixel", "json", json={
        "help": "the probe as JSON: on stdout, or into FILE"})
    view = sub.add_parser("view", help="open an interactive window")
    add_flags(view, *SCENE_FLAGS, "save", "hide_panel", "frame_log")
    batch = sub.add_parser("batch", help="render many meshes from many views (a dataset), on a "
                           "pool of worker processes")
    add_flags(batch, "inputs", "output", "scene", "size", "msaa", "color_space", "background",
              "normals", "show", "material", "views", "orbit", "elevation", "seed", "workers",
              "max_items_per_worker", "timeout", "aov", "overwrite", "ray", "gpus_per_actor",
              "device", **BATCH_OWN)
    bench = sub.add_parser("bench", help="benchmark run time against error (about 2.5 minutes)")
    add_flags(bench, "quick", "json", "plot", "only", "batch", "pyrender_python", "clips",
              "viewer")
    for command in (render, view, bench, batch, probe):
        loudness = command.add_mutually_exclusive_group()
        loudness.add_argument("-q", "--quiet", action="store_true",
                              help="print errors only (no warnings, no path written)")
        loudness.add_argument("-v", "--verbose", action="store_true",
                              help="also print what is loaded and how long each step takes")
    for subparser in _subcommands(parser).values():
        if isinstance(subparser, _Parser):
            subparser.siblings = _subcommands(parser)
    return parser


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The subcommands' parsers by name."""
    return {name: p for a in parser._actions if isinstance(a, argparse._SubParsersAction)
            for name, p in a.choices.items()}


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "render": cmd_render, "view": cmd_view, "bench": cmd_bench, "batch": cmd_batch,
    "probe": cmd_probe,
}


def _stop_cleanly_on_signals(on: bool = True) -> contextlib.AbstractContextManager[None]:
    """With ``on``, SIGTERM and SIGHUP raise ``Stopped`` while the command runs (the
    handlers the caller had are put back after it: ``main`` may be called in a longer-lived
    process)."""
    def stop(signum: int, frame: object) -> None:
        raise Stopped(signum)

    return signals_handled(stop, ("SIGTERM", "SIGHUP") if on else ())


#: The commands after which ``run`` ends the process at once: their outputs are written
#: (atomically) and closed and their threads and worker processes joined, and they hold
#: nothing outside the process for a teardown to release (the viewer has a window; a batch
#: on Ray has Ray's own shutdown to run: ``_ends_at_once``).
ENDS_AT_ONCE = frozenset({"render", "batch"})


def _ends_at_once(args: argparse.Namespace) -> bool:
    return args.command in ENDS_AT_ONCE and not getattr(args, "ray", None)


def run() -> NoReturn:
    """The ``phongview`` command (the console script, ``python -m phongview``): ``main``,
    then the exit. After ``render`` (and a local ``batch``) the process ends at once, its
    standard streams flushed:
    Python's teardown of some 330 modules and the GL driver's destructors took 30-55 ms here,
    more than a tenth of a one-shot render of the default scene. Not under a profiler or a
    tracer (cProfile, coverage), which write their results in that teardown. A caller of
    ``main`` keeps its process as it is."""
    args = _parse(None)
    code = 2 if args is None else _dispatch(args)
    observed = sys.getprofile() is not None or sys.gettrace() is not None
    if args is not None and _ends_at_once(args) and not observed:
        end_now(code)
    sys.exit(code)


def main(argv: Sequence[str] | None = None) -> int:
    args = _parse(argv)
    return 2 if args is None else _dispatch(args)


def _parse(argv: Sequence[str] | None) -> argparse.Namespace | None:
    """The arguments, or None (the help printed) when no subcommand is given; a usage error
    exits 2."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # reported by the subcommand's parser (its help, its flags suggested), unless
        words = list(sys.argv[1:] if argv is None else argv)  # it came before the subcommand
        command = _subcommands(parser).get(args.command or "", parser)
        if args.command is None or (extra[0] in words
                                    and words.index(extra[0]) < words.index(args.command)):
            command = parser
        command.error(f"unrecognized arguments: {' '.join(extra)}")
    if args.command is None:  # no subcommand: what there is to do, as a usage error
        parser.print_help(sys.stderr)
        return None
    return args


def _dispatch(args: argparse.Namespace) -> int:
    setup_logging(args)
    if not os.environ.get("PHONGVIEW_DEBUG"):  # numpy's overflow notes on bad input: two
        warnings.simplefilter("ignore", RuntimeWarning)  # lines of code, not our one line
    try:
        # Not the viewer: it blocks in glfw's event wait, where Python's handlers never run,
        # and SIGTERM must still end it.
        with _stop_cleanly_on_signals(args.command != "view"):
            return COMMANDS[args.command](args)
    except UsageError as exc:  # as argparse's: the help to read
        print_error(UsageError(f"{exc} (see phongview {args.command} --help)"))
        return 2
    except PhongviewError as exc:
        print_error(exc)
    except KeyboardInterrupt as exc:  # Ctrl+C, or a signal that _stop_cleanly_on_signals took
        signum = Stopped.signal_of(exc)
        said = "interrupted" if signum == signal.SIGINT else \
            f"stopped by {signal.Signals(signum).name}"
        say(f"phongview: error: {said}")
        return 128 + signum  # as a shell reports a signal
    except MemoryError:
        say("phongview: error: out of memory")
    except OSError as exc:  # the system refused a path: too long a name, no permission...
        if os.environ.get("PHONGVIEW_DEBUG"):
            raise
        where = f": {shortened(str(exc.filename))}" if exc.filename else ""
        say(f"phongview: error: {exc.strerror or exc}{where}")
    except Exception as exc:  # a bug of ours: still one line, with a way to see more
        if os.environ.get("PHONGVIEW_DEBUG"):
            raise
        text = str(exc).strip().splitlines()
        say(f"phongview: error: internal error ({type(exc).__name__}: "
            f"{text[0] if text else ''}); set PHONGVIEW_DEBUG=1 for the traceback")
    return EXIT_ERROR


if __name__ == "__main__":  # pragma: no cover
    run()

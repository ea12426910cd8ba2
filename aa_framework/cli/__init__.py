"""The ``aa`` command. Each subcommand lives in a module of its own in this package."""

from __future__ import annotations

import os
import sys
import traceback

import click

from .. import __version__
from ..errors import AAError, terminate_as_interrupt


# Each subcommand's module, imported only when that command runs (or help lists it), so
# that `aa --version` and each command pay only for what they use.
COMMANDS = {
    "run": "run",
    "validate": "validate",
    "show": "show",
    "tasks": "tasks",
    "plugins": "plugins",
    "plan": "plan",
    "schema": "schema",
    "report": "report",
}


class LazyGroup(click.Group):
    """A click group whose commands are the ``command`` of the modules in :data:`COMMANDS`."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        module = COMMANDS.get(name)
        if module is None:
            return None
        import importlib

        return importlib.import_module(f".{module}", __name__).command


class Context:
    def __init__(self, debug: bool):
        self.debug = debug


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.option("--debug", is_flag=True, help="Show tracebacks instead of one-line errors (anywhere on the line).")
@click.version_option(version=__version__, prog_name="aa")  # not package_name=: importlib.metadata costs 20 ms
@click.pass_context
def cli(ctx: click.Context, debug: bool) -> None:
    """Anticipate & Act: anticipate upcoming household tasks with a language model, plan
    them jointly with a classical planner, and execute the plan in simulation.

    \b
    Start with:
      aa run configs/default.yaml      run the offline default episode
      aa plugins                       what is installed
      aa validate CONFIG               check a config before a long run
      aa show DIR                      look inside a results folder

    Exit status: 0 done, 1 the run failed, 2 bad input.
    """
    ctx.obj = Context(debug)


def _error(message: str) -> None:
    for line in str(message).strip().splitlines() or [""]:
        click.echo(f"error: {line}", err=True)
        break


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``aa`` script: one-line errors, DESIGN.md's exit statuses."""
    args = list(sys.argv[1:] if argv is None else argv)
    # --debug is accepted anywhere on the line (before a `--`), not only before the command
    cut = args.index("--") if "--" in args else len(args)
    debug = "--debug" in args[:cut] or bool(os.environ.get("AA_DEBUG"))
    args = [a for a in args[:cut] if a != "--debug"] + args[cut:]
    if not args:
        args.append("--help")
    if debug:
        args.insert(0, "--debug")
    try:
        with terminate_as_interrupt():  # SIGTERM ends every command as Ctrl-C does
            code = cli.main(args=args, prog_name="aa", standalone_mode=False)
    except AAError as exc:
        if debug:
            traceback.print_exc()
        _error(str(exc))
        sys.exit(exc.exit_code)
    except click.UsageError as exc:
        _error(exc.format_message() if hasattr(exc, "format_message") else str(exc))
        sys.exit(2)
    except click.ClickException as exc:
        _error(exc.format_message())
        sys.exit(exc.exit_code)
    except click.exceptions.Abort:  # click's name for KeyboardInterrupt (Ctrl-C, or SIGTERM above)
        _error("interrupted")
        sys.exit(1)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        _error("interrupted")
        sys.exit(130)
    except Exception as exc:  # a bug: say what, and how to see more
        if debug:
            traceback.print_exc()
        _error(f"{type(exc).__name__}: {exc} (run with --debug for the traceback)")
        sys.exit(1)
    sys.exit(code if isinstance(code, int) else 0)


def script() -> None:
    """The ``aa`` console script: :func:`main`, then an exit that skips the interpreter's
    teardown of its modules (about 0.1 s once pydantic's are loaded: a tenth of a small
    ``aa plan``). What an exit must do is done first: the standard streams are flushed and
    the ``atexit`` handlers run (translator workers, temporary folders, logging). With a
    thread still running, the normal exit waits for it."""
    import threading

    try:
        main()
        code: object = 0
    except SystemExit as exc:
        code = exc.code
    if not isinstance(code, int) or threading.active_count() > 1:
        sys.exit(code)
    import atexit

    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing left to say
            pass
    atexit._run_exitfuncs()
    os._exit(code)

"""What the ``pushviz`` subcommands share: the program name, the one-line error and the help
formatter."""

from __future__ import annotations

import argparse
import sys

PROG = "pushviz"


class DefaultsFormatter(argparse.HelpFormatter):
    """Appends "(default: ...)" to an option's help unless it has one or its default is None."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "(default" in text or action.default in (None, argparse.SUPPRESS) or not \
                action.option_strings:
            return text
        default = action.default
        if isinstance(default, tuple | list):
            default = " ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in default) \
                or "none"
        return f"{text} (default: {default})"


def error(message: str) -> int:
    """Print ``pushviz: error: MESSAGE`` on stderr and return the exit status 2."""
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


def raise_interrupt(signum, frame):
    """A signal handler that ends the work as Ctrl-C does."""
    raise KeyboardInterrupt

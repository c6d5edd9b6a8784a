"""The ``inertia-score`` command of the wheel: the Rust command line, run in process.

Here only the hand-over: ``sys.argv`` to the core's own entry (``app::main_with_args``), its
exit code back to the shell. The command and the Python API are one build, so they cannot
disagree. Not here: any argument handling (clap does it, in the core).
"""

import signal
import sys

from . import _native


def main() -> None:
    # Ctrl-C ends the command as it ends the native binary (Python's handler would only set a
    # flag that the Rust core never reads).
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    sys.exit(_native.cli_main(sys.argv))


if __name__ == "__main__":
    main()

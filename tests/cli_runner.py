"""Running the command line in-process for the CLI tests."""

from __future__ import annotations

import pytest

from chainedform.cli import main


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """``chainedform *args``: the exit code (argparse's included), stdout and stderr."""
    try:
        code = main(list(args))
    except SystemExit as exc:  # argparse errors
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err

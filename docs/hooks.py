"""MkDocs hook: the command-line page's `<!-- treedyn-cli -->` marker becomes the help of
``treedyn`` and of each command, printed by treedyn.cli's own argparse parser (so the page
cannot drift from the code). The parser runs in a child process: importing treedyn in the
MkDocs process would make griffe read the compiled ``_core`` instead of its stubs."""

from __future__ import annotations

import os
import subprocess
import sys

MARKER = "<!-- treedyn-cli -->"


def cli_reference() -> str:
    """The Markdown of the reference (run in the child process)."""
    import argparse

    from treedyn.cli import build_parser

    parser = build_parser()
    parts = ["```text", parser.format_help().rstrip(), "```"]
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        parts += ["", f"## treedyn {name}", "", "```text", p.format_help().rstrip(), "```"]
    return "\n".join(parts)


def on_page_markdown(markdown: str, page, config, files) -> str:
    if MARKER in markdown:
        # argparse wraps at the terminal's width: a fixed one
        env = {**os.environ, "COLUMNS": "80"}
        run = subprocess.run([sys.executable, __file__], env=env, capture_output=True, text=True)
        if run.returncode != 0:
            raise RuntimeError(f"the CLI reference could not be generated: {run.stderr.strip()}")
        markdown = markdown.replace(MARKER, run.stdout.rstrip())
    return markdown


if __name__ == "__main__":
    print(cli_reference())

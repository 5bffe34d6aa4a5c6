"""The documentation site's sources (mkdocs build --strict itself runs in make test): the API
reference covers every public member of the compiled core with a docstring, the CLI page is
generated from the parser, and the pages and README list the extras of treedyn._optional."""

from __future__ import annotations

import inspect
import pathlib
import subprocess
import sys

import pytest

import treedyn._core as core
from treedyn._optional import EXTRAS
from treedyn.cli import build_parser

ROOT = pathlib.Path(__file__).resolve().parent.parent


def test_the_stubs_with_the_extension_document_every_public_member_of_the_core():
    griffe = pytest.importorskip("griffe")
    # the same loading as mkdocs.yml's (stubs only, the docstrings extension): in a child process,
    # since griffe would inspect the compiled module where it is already imported
    code = f"""
import griffe, json
ext = griffe.load_extensions({str(ROOT / "docs" / "griffe_core.py")!r} + ":CoreDocstrings")
loader = griffe.GriffeLoader(extensions=ext, search_paths=[{str(ROOT / "python")!r}], allow_inspection=False)
stub = loader.load("treedyn")["_core"]
out = {{}}
for name, obj in stub.members.items():
    if not name.startswith("_") and not obj.is_alias:
        members = obj.members if obj.is_class else {{}}
        out[name] = [bool(obj.docstring), {{m: bool(o.docstring) for m, o in members.items() if not o.is_alias}}]
print(json.dumps([str(stub.filepath), out]))
"""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    import json

    path, stub = json.loads(run.stdout)
    assert path.endswith("_core.pyi")
    missing, undocumented = [], []
    for name in (n for n in dir(core) if not n.startswith("_")):
        live = getattr(core, name)
        if name not in stub:
            missing.append(name)
            continue
        documented, members = stub[name]
        if not documented and (inspect.isclass(live) or inspect.isroutine(live)):
            undocumented.append(name)
        if inspect.isclass(live):
            for m in dir(live):
                if m.startswith("_") or hasattr(BaseException, m):
                    continue
                if m not in members:
                    missing.append(f"{name}.{m}")
                elif not members[m]:
                    undocumented.append(f"{name}.{m}")
    assert not missing, f"in the compiled core but not in _core.pyi (left out of the API reference): {missing}"
    assert not undocumented, f"no docstring in _core.pyi nor the compiled core: {undocumented}"


def test_the_cli_page_is_generated_from_the_parser():
    assert "<!-- treedyn-cli -->" in (ROOT / "docs" / "cli.md").read_text()
    run = subprocess.run([sys.executable, str(ROOT / "docs" / "hooks.py")], capture_output=True, text=True,
                         check=True, env={"COLUMNS": "80", "PATH": ""})
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, p in sub.choices.items():
        assert f"## treedyn {name}" in run.stdout
        for action in p._actions:
            for flag in action.option_strings:
                assert flag in run.stdout, (name, flag)


def test_pages_and_readme_list_the_extras():
    install = (ROOT / "docs" / "install.md").read_text()
    readme = (ROOT / "README.md").read_text()
    for extra, packages in EXTRAS.items():
        row = next((line for line in install.splitlines() if line.startswith(f"| `{extra}` |")), None)
        assert row is not None, extra
        for package in packages:
            assert package in row, (extra, package)
            assert package in readme, (extra, package)
        assert f"`{extra}`" in readme
    assert "make docs" in readme and "docs/install.md" in readme

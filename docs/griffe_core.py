"""Griffe extension for the API reference: python/treedyn/_core.pyi gives the compiled core's
signatures and types, and the members it leaves without a docstring get the compiled module's
(the binding's Rust doc comments, what ``help(treedyn.Model.rnea)`` shows), and a function the
stubs declare only by its ``@overload`` signatures becomes a member that shows them; Sphinx roles
(:func:`x`, :class:`x`, ...) in any docstring become code spans."""

from __future__ import annotations

import importlib
import inspect
import re

import griffe

ROLE = re.compile(r":(?:func|class|meth|mod|attr|data|exc|obj):`~?([^`]+)`")


def _walk(obj):
    yield obj
    for member in obj.members.values():
        if not member.is_alias:
            yield from _walk(member)


class CoreDocstrings(griffe.Extension):
    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        if pkg.name != "treedyn":
            return

        core = importlib.import_module("treedyn._core")
        # a function the stubs declare only by its @overload signatures (no implementation) is kept
        # by griffe apart from the members: make it a member that carries its overloads
        for obj in list(_walk(pkg["_core"])):
            if obj.is_class or obj.is_module:
                for name, overloads in obj.overloads.items():
                    if name not in obj.members and overloads:
                        last = overloads[-1]
                        func = griffe.Function(name, lineno=overloads[0].lineno, endlineno=last.endlineno,
                                               parameters=last.parameters, returns=last.returns,
                                               decorators=[d for d in last.decorators if "overload" not in str(d.value)])
                        func.overloads = overloads
                        obj.set_member(name, func)
        for obj in _walk(pkg):
            if obj.docstring is None and obj.path.startswith("treedyn._core."):
                live = core
                for part in obj.path.split(".")[2:]:
                    live = getattr(live, part, None)
                documented = inspect.isclass(live) or inspect.isroutine(live) or inspect.isdatadescriptor(live)
                doc = inspect.getdoc(live) if documented else None
                if doc:
                    obj.docstring = griffe.Docstring(doc, parent=obj)
            if obj.docstring is not None:
                obj.docstring.value = ROLE.sub(r"`\1`", obj.docstring.value)

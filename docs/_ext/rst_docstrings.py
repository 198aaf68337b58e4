"""Griffe extension: the reST bits of pinuam's Google-style docstrings, as Markdown.

The docstrings keep their reST maths and roles (they read well in ``help()``); before
mkdocstrings parses a docstring, this rewrites, in the rendered copy only:

* ``.. math::`` directives (one-line or indented block) -> ``$$ ... $$`` blocks,
  rendered by ``pymdownx.arithmatex`` (generic mode) and MathJax in the browser;
* ``:math:`x``` -> ``$x$``;
* ``:func:`x```, ``:class:`~a.b.C``` and the other Python-domain roles -> code spans;
* ``a, b: description`` in an ``Args:`` section (one entry for several parameters)
  -> one entry each, as griffe's Google parser expects.

It also leaves the special methods of classes (``__eq__``, ``__post_init__``...) out of
the reference, except ``__call__`` (``__init__`` is merged into its class).

Loaded from ``mkdocs.yml`` (``extensions: [docs/_ext/rst_docstrings.py]``).
"""

from __future__ import annotations

import re
from typing import Any

import griffe

_DIRECTIVE = re.compile(r"^(?P<indent>[ \t]*)\.\. math::[ \t]*(?P<rest>.*)$")
_INLINE_MATH = re.compile(r":math:`(?P<body>[^`]+)`")
_ROLE = re.compile(
    r":(?:py:)?(?:func|class|meth|attr|mod|data|exc|obj|const|type|ref|doc)"
    r":`(?P<tilde>~?)(?P<target>[^`]+)`"
)


def _indent_of(line: str) -> int:
    return len(line) - len(line.lstrip())


def convert_math_blocks(text: str) -> str:
    """Turn every ``.. math::`` directive into a ``$$`` block at the directive's indent."""
    lines = text.splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        m = _DIRECTIVE.match(lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        indent = m.group("indent")
        body: list[str] = [m.group("rest").strip()] if m.group("rest").strip() else []
        i += 1
        # the directive's content: every following line that is blank or indented deeper
        # (a one-line directive may continue on deeper-indented lines)
        block: list[str] = []
        while i < len(lines) and (
            not lines[i].strip() or _indent_of(lines[i]) > len(indent.expandtabs())
        ):
            block.append(lines[i])
            i += 1
        while block and not block[-1].strip():  # trailing blank lines belong to the text
            block.pop()
            i -= 1
        deeper = [_indent_of(b) for b in block if b.strip()]
        cut = min(deeper) if deeper else 0
        body += [b[cut:].rstrip() if b.strip() else "" for b in block]
        while body and not body[0]:
            body.pop(0)
        if out and out[-1].strip():
            out.append("")
        out += [f"{indent}$$"] + [f"{indent}{b}" if b else "" for b in body] + [f"{indent}$$"]
        if i < len(lines) and lines[i].strip():
            out.append("")
    return "\n".join(out)


_SECTION = re.compile(r"^(?P<indent>[ \t]*)(?P<title>[A-Z][A-Za-z ]*):[ \t]*$")
_ARGS_TITLES = {"Args", "Arguments", "Parameters", "Params"}
_MULTI_ARG = re.compile(
    r"^(?P<indent>[ \t]+)(?P<names>[A-Za-z_]\w*(?:,[ \t]*[A-Za-z_]\w*)+):[ \t]+(?P<desc>.*)$"
)


def split_multi_args(text: str) -> str:
    """``a, b: desc`` in an Args section -> ``a: As ``b``.`` and ``b: desc``."""
    out: list[str] = []
    section_indent: int | None = None  # indent of the current Args title, if in one
    for line in text.splitlines():
        sec = _SECTION.match(line)
        if sec:
            in_args = sec.group("title") in _ARGS_TITLES
            section_indent = _indent_of(line) if in_args else None
        elif section_indent is not None and line.strip() and _indent_of(line) <= section_indent:
            section_indent = None
        m = _MULTI_ARG.match(line) if section_indent is not None else None
        if m:
            names = [n.strip() for n in m.group("names").split(",")]
            ind = m.group("indent")
            out += [f"{ind}{n}: As ``{names[-1]}``." for n in names[:-1]]
            out.append(f"{ind}{names[-1]}: {m.group('desc')}")
        else:
            out.append(line)
    return "\n".join(out)


def _role(m: re.Match[str]) -> str:
    target = m.group("target")
    if "<" in target and target.endswith(">"):  # :ref:`text <target>`
        target = target.split("<", 1)[0].strip()
    if m.group("tilde"):
        target = target.rsplit(".", 1)[-1]
    return f"`{target}`"


def rst_to_markdown(text: str) -> str:
    """The whole rewrite of one docstring (idempotent on text without reST)."""
    text = split_multi_args(convert_math_blocks(text))
    text = _INLINE_MATH.sub(lambda m: f"${m.group('body').strip()}$", text)
    return _ROLE.sub(_role, text)


class RstDocstrings(griffe.Extension):
    """Rewrites each docstring's reST maths and roles before it is parsed."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:  # noqa: D102
        if obj.docstring is not None:
            obj.docstring.value = rst_to_markdown(obj.docstring.value)

    def on_class_members(self, *, cls: griffe.Class, **kwargs: Any) -> None:  # noqa: D102
        for name in [n for n in cls.members if _is_hidden_special(n)]:
            del cls.members[name]


def _is_hidden_special(name: str) -> bool:
    return name.startswith("__") and name.endswith("__") and name not in ("__call__", "__init__")

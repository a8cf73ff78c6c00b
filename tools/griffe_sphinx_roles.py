"""A griffe extension for the documentation site (mkdocs.yml): flexarm's docstrings name other objects by
Sphinx roles (``:func:`solve_plan```, ``:class:`~flexarm.sim.Trace```), which Markdown would show as
written; this shows each as code, its target (after ``~``: the target's last part) as the text."""
from __future__ import annotations

import re

import griffe

ROLE = re.compile(r":(?:py:)?(?:mod|class|func|meth|attr|data|obj|exc|const):`(~?)([^`<]*?)(?:\s*<([^`>]+)>)?`")


def plain(text: str) -> str:
    """``text`` with every Sphinx role written as a code span."""
    def one(m: re.Match) -> str:
        tilde, title, target = m.group(1), m.group(2).strip(), m.group(3)
        if target:  # :func:`title <target>`
            return f"`{title}`"
        return f"`{title.rsplit('.', 1)[-1] if tilde else title}`"
    return ROLE.sub(one, text)


class SphinxRoles(griffe.Extension):
    """Rewrite the roles of each object's docstring as it is loaded."""

    def on_instance(self, *, obj: griffe.Object, **kwargs) -> None:
        if obj.docstring is not None and ":`" in obj.docstring.value:
            obj.docstring.value = plain(obj.docstring.value)

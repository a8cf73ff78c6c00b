"""The documentation site (mkdocs.yml, docs/): every ```python block of its pages runs as written, and
the API reference (docs/reference/) covers every name of each public module's ``__all__``.

A block runs alone, in a fresh namespace, in a temporary directory; a block whose fence is preceded by
the line ``<!-- slow -->`` (blank lines between allowed) is in the slow set (`pytest -m slow`)."""
from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SRC = ROOT / "src"
SLOW_MARK = "<!-- slow -->"
FENCE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.M | re.S)


def python_blocks(path: Path) -> list[tuple[int, str, bool]]:
    """(line of the fence, source, slow) of each ```python block of a markdown page."""
    text = path.read_text(encoding="utf-8")
    blocks = []
    for m in FENCE.finditer(text):
        before = text[: m.start()].rstrip("\n").splitlines()
        while before and not before[-1].strip():
            before.pop()
        slow = bool(before) and before[-1].strip() == SLOW_MARK
        blocks.append((text.count("\n", 0, m.start()) + 1, m.group(1), slow))
    return blocks


def _cases():
    cases = []
    for page in sorted(DOCS.rglob("*.md")):
        if DOCS / "reference" in page.parents:
            continue
        for line, source, slow in python_blocks(page):
            rel = page.relative_to(DOCS).as_posix()
            cases.append(pytest.param(rel, source, id=f"{rel}:{line}",
                                      marks=[pytest.mark.slow] if slow else []))
    return cases


CASES = _cases()


def test_the_tutorials_have_code():
    tutorials = sorted((DOCS / "tutorials").glob("*.md"))
    assert len(tutorials) >= 6
    for page in tutorials:
        assert python_blocks(page), f"{page.name} has no ```python block"


@pytest.mark.parametrize(("page", "source"), CASES)
def test_block_runs(page, source, tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    monkeypatch.chdir(tmp_path)
    code = compile(source, f"docs/{page}", "exec")
    try:
        exec(code, {"__name__": "__docs__"})
    finally:
        plt.close("all")


# --- the API reference ---------------------------------------------------------------------------------

def public_modules() -> dict[str, list[str]]:
    """Each public module of src/flexarm (no part of its name starting with '_') that has ``__all__`` ->
    that list, read from the source."""
    found = {}
    for f in sorted((SRC / "flexarm").rglob("*.py")):
        parts = list(f.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        if any(p.startswith("_") for p in parts):
            continue
        tree = ast.parse(f.read_text(encoding="utf-8"))
        for node in tree.body:
            targets = node.targets if isinstance(node, ast.Assign) else [getattr(node, "target", None)]
            if any(getattr(t, "id", None) == "__all__" for t in targets) and node.value is not None:
                found[".".join(parts)] = list(ast.literal_eval(node.value))
    return found


def reference_blocks() -> list[tuple[str, list[str] | None]]:
    """(identifier, members or None) of each ``::: identifier`` block of docs/reference/*.md."""
    blocks = []
    for page in sorted((DOCS / "reference").glob("*.md")):
        lines = page.read_text(encoding="utf-8").splitlines()
        for i, line in enumerate(lines):
            m = re.match(r"^:::\s+(\S+)\s*$", line)
            if not m:
                continue
            members, j = None, i + 1
            while j < len(lines) and (lines[j].startswith(" ") or not lines[j].strip()):
                if re.match(r"^\s+members:\s*$", lines[j]):
                    members = []
                    j += 1
                    while j < len(lines) and re.match(r"^\s+-\s+\S+", lines[j]):
                        members.append(lines[j].split("-", 1)[1].strip())
                        j += 1
                    continue
                j += 1
            blocks.append((m.group(1), members))
    return blocks


def test_the_public_modules_are_found():
    modules = public_modules()
    assert {"flexarm", "flexarm.model", "flexarm.ocp", "flexarm.control", "flexarm.sim",
            "flexarm.benchmark"} <= set(modules)
    assert not any(name.split(".")[-1].startswith("_") for name in modules)


def test_the_reference_documents_every_public_name():
    blocks = reference_blocks()
    missing = []
    for module, names in public_modules().items():
        listed = {n for ident, members in blocks if ident == module and members for n in members}
        mod = None
        for name in names:
            if name in listed:
                continue
            # a name shadowed by a submodule of the same name (flexarm.model.discretize) is documented by
            # a block of its own, on the object the module exports
            own = [ident for ident, _ in blocks if ident.rsplit(".", 1)[-1] == name]
            if own:
                mod = mod or importlib.import_module(module)
                target = getattr(mod, name)
                ok = False
                for ident in own:
                    where, _, attr = ident.rpartition(".")
                    try:
                        ok = ok or getattr(importlib.import_module(where), attr) is target
                    except ImportError:
                        pass
                if ok:
                    continue
            missing.append(f"{module}.{name}")
    assert not missing, f"not in docs/reference/*.md: {missing}"


def test_the_reference_lists_only_real_names():
    modules = public_modules()
    wrong = [f"{ident}.{n}" for ident, members in reference_blocks() if members and ident in modules
             for n in members if n not in modules[ident]]
    assert not wrong, f"listed in docs/reference/*.md but not in the module's __all__: {wrong}"


@pytest.mark.slow
def test_the_site_builds_without_warnings(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings_handlers.python")
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    assert (tmp_path / "site" / "index.html").is_file()


def test_the_boards_page_tables_are_the_readmes():
    """docs/boards.md is the README's section on the boards, rearranged: each of its table rows (where the
    numbers are) is a row of the README, so that a row changed there cannot be left behind here."""
    readme = {line.strip() for line in (ROOT / "README.md").read_text(encoding="utf-8").splitlines()}
    rows = [line.strip() for line in (DOCS / "boards.md").read_text(encoding="utf-8").splitlines()
            if line.startswith("|")]
    assert rows and [row for row in rows if row not in readme] == []

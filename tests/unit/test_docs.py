"""The user documentation: a README of at most about 200 lines that holds the two commands
and says why each dependency is there, and links between the documents that resolve."""

from __future__ import annotations

import re
import tomllib

from tests.conftest import INDENTATION_CASE, REPOSITORY

README = REPOSITORY / "README.md"
DOCUMENTS = [README, REPOSITORY / "CHANGELOG.md", *sorted((REPOSITORY / "docs").rglob("*.md"))]
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


def test_the_readme_is_at_most_200_lines_with_its_two_commands():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200
    assert "```bash\npip install -e . && fragdem run cases/indentation.toml\n```" in text
    assert '```bash\npip install -e ".[test]" && python3 -m pytest -q\n```' in text
    project = tomllib.loads((REPOSITORY / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["scripts"]["fragdem"] == "fragdem.cli:app" and "test" in project["optional-dependencies"]
    assert INDENTATION_CASE.is_file()
    for section in ("## Two commands", "## A tour of the commands", "## The deck at a glance", "## Documentation",
                    "## Dependencies and why", "## Layout"):
        assert section in text, section
    assert re.search(r"!\[[^\]]*\]\(docs/study/fragments_side_by_side\.png\)", text)


def test_the_readme_says_why_each_dependency_is_used():
    project = tomllib.loads((REPOSITORY / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    text = README.read_text(encoding="utf-8")
    why = text[text.index("## Dependencies and why"):text.index("## Layout")].lower()
    names = [re.split(r"[<>=\[ ]", requirement)[0] for requirement in project["dependencies"]]
    names += [re.split(r"[<>=\[ ]", requirement)[0] for extra in project["optional-dependencies"].values()
              for requirement in extra]
    for name in set(names):
        assert name.lower() in why, name


def test_every_relative_link_of_the_documents_resolves():
    broken = []
    for document in DOCUMENTS:
        for target in LINK.findall(document.read_text(encoding="utf-8")):
            if re.match(r"[a-z]+://", target) or target.startswith("mailto:"):
                continue
            if not (document.parent / target).exists():
                broken.append(f"{document.relative_to(REPOSITORY)}: {target}")
    assert not broken, broken


def test_no_document_cites_a_file_outside_the_repository():
    for document in DOCUMENTS:
        text = document.read_text(encoding="utf-8")
        assert "DESIGN.md" not in text, document


def test_the_docs_site_lists_every_page():
    """mkdocs.yml (the site `.ci/run` builds with --strict) has every page of docs/ in its
    navigation, so none is built unreachable."""
    text = (REPOSITORY / "mkdocs.yml").read_text(encoding="utf-8")
    listed = set(re.findall(r"^\s+- [^:]+: (\S+\.md)$", text, flags=re.MULTILINE))
    pages = {path.relative_to(REPOSITORY / "docs").as_posix() for path in (REPOSITORY / "docs").rglob("*.md")}
    assert listed == pages

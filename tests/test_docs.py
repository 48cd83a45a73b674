"""The documentation: the generated pages are current, the README stays short and every page
it or the site's navigation names exists."""

import re
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def test_generated_pages_are_current():
    """docs/paper-map.md and docs/cli.md as docs/generate.py writes them from the source."""
    done = subprocess.run([sys.executable, str(ROOT / "docs" / "generate.py"), "--check"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_paper_map_names_the_main_equations():
    text = (ROOT / "docs" / "paper-map.md").read_text()
    for label in ("adapt_law", "ch6_p_1", "ch6_p_2", "ocp_goal", "system", "Problem 1",
                  "Problem 2", "Theorem 1", "Corollary 2"):
        assert f"| {label} |" in text, label


def test_readme_is_short_and_its_links_resolve():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.encode()) <= 10_000
    links = re.findall(r"\]\(([^)#]+)\)", readme)
    local = [link for link in links if not link.startswith("http")]
    assert local and all((ROOT / link).exists() for link in local), local


def test_every_page_in_the_site_navigation_exists():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())

    def pages(nav):
        for item in nav:
            for value in item.values():
                if isinstance(value, list):
                    yield from pages(value)
                else:
                    yield value
    names = list(pages(config["nav"]))
    assert len(names) >= 15
    for name in names:
        assert (ROOT / "docs" / name).exists(), name

from pathlib import Path

from evobrains.config import reference_markdown

ROOT = Path(__file__).resolve().parents[1]


def test_config_reference_is_current():
    text = (ROOT / "docs" / "config.md").read_text()
    assert text.strip() == reference_markdown().strip(), (
        "docs/config.md is stale: run `python -m evobrains.config > docs/config.md`"
    )

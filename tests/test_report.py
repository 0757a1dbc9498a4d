import base64
import io
import re

from PIL import Image

from evobrains.experiments.claims import Claim
from evobrains.report import save_figure, write_html_report
from evobrains.report.figures import plt
from evobrains.report.html import compact


def images_of(html):
    return re.findall(r'<img alt="[^"]*" src="data:(image/[a-z+]+);base64,([A-Za-z0-9+/=]+)"', html)


def test_report_is_self_contained_and_every_image_decodes(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    paths = save_figure(fig, tmp_path / "figs", "line")
    assert paths["png"].is_file() and paths["svg"].read_text().startswith("<?xml")
    claims = [
        Claim("c1", "a claim", {"x": [1.23456, 2.0], "p": {"q": 0.5}}, True),
        Claim("c2", "another", {"y": 3}, False, note="why"),
    ]
    out = write_html_report(
        tmp_path / "r.html",
        "T",
        [
            ("heading", "H"),
            ("text", "para one\n\npara two"),
            ("figure", paths["png"], "cap"),
            ("figure", paths["svg"], "svg cap"),
            ("claims", claims),
            ("table", [{"a": 1.5}]),
            ("config", {"population": 5}),
        ],
    )
    html = out.read_text()
    assert 'src="http' not in html and 'src="file' not in html  # nothing to fetch
    imgs = images_of(html)
    assert len(imgs) == 2
    png = Image.open(io.BytesIO(base64.b64decode(imgs[0][1])))
    assert png.format == "PNG" and png.size[0] > 100
    assert imgs[1][0] == "image/svg+xml"
    assert "does not hold" in html and "holds" in html and "git commit" in html
    assert "x: [1.235, 2]" in html


def test_missing_figure_is_shown_as_missing(tmp_path):
    html = write_html_report(
        tmp_path / "r.html", "T", [("figure", tmp_path / "nope.png", "")]
    ).read_text()
    assert "missing figure nope" in html


def test_compact_rounds_and_nests():
    assert compact({"a": {"b": [0.123456, 1]}}) == "a:\n  b: [0.1235, 1]"

import base64
import io
import re

from PIL import Image

from evobrains.experiments.claims import Claim
from evobrains.report import save_figure, save_figures, write_html_report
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


def _line_figure(k):
    fig, ax = plt.subplots(figsize=(3, 2), layout="constrained")
    ax.plot([0, 1, 2], [k, 0, k * k], label=f"k = {k}")
    ax.set_xlabel("a label long enough to move the layout")
    ax.legend()
    return fig, f"caption {k}"


def test_save_figures_in_workers_equals_one_by_one_and_keeps_the_order(tmp_path):
    specs = [(f"f{k}", lambda k=k: _line_figure(k)) for k in range(4)]
    specs.append(("own", lambda: (None, "wrote its own file")))
    forked = save_figures(specs, tmp_path / "a", workers=2)
    serial = save_figures(specs, tmp_path / "b", workers=1)
    assert [extra for _, extra in forked] == [f"caption {k}" for k in range(4)] + [
        "wrote its own file"
    ]
    assert forked[-1][0] is None and serial[-1][0] is None
    for (pa, _), (pb, _) in zip(forked[:-1], serial[:-1], strict=True):
        assert pa["png"].parent == tmp_path / "a" and pb["png"].parent == tmp_path / "b"
        assert pa["png"].read_bytes() == pb["png"].read_bytes()


def test_save_figure_keeps_the_tight_box_of_savefig(tmp_path):
    """One layout shared by both formats crops the PNG as ``bbox_inches="tight"`` does."""
    fig, _ = _line_figure(3)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    want = Image.open(io.BytesIO(buf.getvalue())).size
    fig2, _ = _line_figure(3)
    got = Image.open(save_figure(fig2, tmp_path, "x")["png"]).size
    assert abs(got[0] - want[0]) <= 2 and abs(got[1] - want[1]) <= 2


def _cells(line):
    # split a pipe-table row on unescaped pipes
    return re.split(r"(?<!\\)\|", line.strip())[1:-1]


def test_markdown_beside_the_page_links_figures_and_keeps_tables_whole(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    png = save_figure(fig, tmp_path / "figs", "line")["png"]
    claims = [Claim("c1", "a claim", {"x": 1.0}, True, note="rule 1",
                    deciding={"x": 1.0, "p": {"q": 0.5}}),
              Claim("c2", "b | c", {"y": [1, 2]}, False)]  # fmt: skip
    rows = [{"arm": "a|b", "fitness": 15.123456, "note": "two\nlines"}, {"arm": "c"}]
    write_html_report(
        tmp_path / "out" / "report.html",
        "T",
        [
            ("heading", "H"),
            ("text", "one\n\ntwo"),
            ("figure", png, "cap [1]"),
            ("table", rows),
            ("claims", claims),
            ("config", {"population": 5}),
        ],  # fmt: skip
    )
    md = (tmp_path / "out" / "report.md").read_text()
    assert md.startswith("# T\n\n## H\n\none\n\ntwo\n\n")
    link = re.search(r"!\[cap \(1\)\]\(([^)]+)\)", md).group(1)
    assert link == "../figs/line.png" and (tmp_path / "out" / link).is_file()
    tables = [[ln for ln in block.splitlines()] for block in md.split("\n\n") if block[:1] == "|"]
    assert len(tables) == 3  # rows, claims, environment
    for t in tables:
        assert len({len(_cells(ln)) for ln in t}) == 1, t  # every row as wide as the header
    assert _cells(tables[0][2]) == [" a\\|b ", " 15.12 ", " two<br>lines "]
    assert _cells(tables[0][3]) == [" c ", "  ", "  "]
    assert "**c1**: a claim" in tables[1][2] and "**holds**" in tables[1][2]
    assert "x: 1<br>p:<br>&nbsp;&nbsp;q: 0.5" in tables[1][2]  # nested, still indented
    assert "b \\| c" in tables[1][3] and "**does not hold**" in tables[1][3]
    assert "```toml\npopulation = 5\n```" in md
    assert any(_cells(ln)[0].strip() == "git commit" for ln in tables[2])


def test_markdown_can_be_left_out(tmp_path):
    write_html_report(tmp_path / "r.html", "T", [("text", "x")], markdown=False)
    assert not (tmp_path / "r.md").exists()


def test_short_cells_stay_on_one_line_and_wide_tables_scroll(tmp_path):
    # a browser breaks "changing-ffnn" at its hyphen in a narrow column (seen in headless
    # Chromium at 1400 px); names and numbers are kept whole, long text still wraps
    long = "a sentence of text that is longer than a name or a number"
    html = write_html_report(
        tmp_path / "r.html",
        "T",
        [("table", [{"arm": "changing-ffnn", "note": long}])],
        markdown=False,
    ).read_text()
    assert "<td class=short>changing-ffnn</td>" in html
    assert f"<td>{long}</td>" in html
    assert "<div class=wide><table><tr><th>arm</th><th>note</th></tr>" in html
    assert "td.short" in html and ".wide{overflow-x:auto}" in html


def test_markdown_text_reads_as_the_text(tmp_path):
    # text that opens a block quote, a heading or a list, or holds a tag, is escaped
    text = "> 3 of 10 seeds\nat the bar\n- 0.5 lower\n\n# 2 is a count, 1. in a row"
    text += "\n\na <details> b"
    write_html_report(tmp_path / "r.html", "T", [("text", text)])
    md = (tmp_path / "r.md").read_text()
    assert "\\> 3 of 10 seeds\nat the bar\n\\- 0.5 lower" in md
    assert "\\# 2 is a count, 1. in a row" in md and "a &lt;details> b" in md
    assert "\n>" not in md.split("## Environment")[0]

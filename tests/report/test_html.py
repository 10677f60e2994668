"""reproduce.html: one self-contained page, read back with a real HTML parser."""

from html.parser import HTMLParser

from matplotlib.figure import Figure

from granwave.report import reproduce as rp


class Page(HTMLParser):
    """The sections (id -> data-verdict), the verdict badges' text, and every tag's attributes."""

    def __init__(self):
        super().__init__()
        self.sections, self.badges, self.tags, self._badge, self._section = {}, {}, [], False, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append((tag, a))
        if tag == "section":
            self._section = a["id"]
            self.sections[a["id"]] = a["data-verdict"]
        self._badge = tag == "span" and a.get("class") == "verdict"

    def handle_data(self, data):
        if self._badge:
            self.badges[self._section] = data
            self._badge = False


def test_every_id_appears_with_its_verdict_and_nothing_is_fetched(tmp_path):
    rows = rp.run(["contact.", "dbt.periodic.speed_settles", "rock.brazilian_average_marble_C"]).rows
    fig = Figure(figsize=(2, 2))
    fig.subplots().plot([0, 1])
    (tmp_path / "figs").mkdir()
    png = tmp_path / "figs" / "contact_sizes.png"
    fig.savefig(png)
    paths = rp.write(rows, tmp_path, [png])
    page = Page()
    page.feed(paths["html"].read_text(encoding="utf-8"))
    page.close()
    assert page.sections == {r.id: r.verdict for r in rows}
    assert page.badges == {r.id: r.verdict for r in rows}
    # self-contained: every image inline, no script, stylesheet link or frame
    images = [a for t, a in page.tags if t == "img"]
    assert len(images) == 2 and all(a["src"].startswith("data:image/png;base64,") for a in images)
    assert not [t for t, a in page.tags if t in ("script", "link", "iframe")]
    assert not [a for t, a in page.tags for k, v in a.items() if k in ("src", "href") and "://" in (v or "")]
    # the figure is linked from the rows of its family, and the conflict's evidence is on the page
    assert ("a", {"href": "#fig-contact_sizes"}) in page.tags
    text = paths["html"].read_text(encoding="utf-8")
    assert "Where the report conflicts with itself" in text and "line ~1717" in text

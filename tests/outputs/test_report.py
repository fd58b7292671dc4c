"""report.html: the summary page links the guide and the full-size images and shows the inputs as thumbnails."""

import re

import pytest


@pytest.mark.slow
def test_the_report_summarises_and_links_rather_than_stacking_every_image(solved):
    result, out = solved
    page = (out / "report.html").read_text()
    assert "href='guide.html'" in page and "complete solution" in page
    links = set(re.findall(r"href='([^']+)'", page))
    written = {p.name for p in out.iterdir()}
    assert {"solution.png", "guide.html"} <= links <= written   # every link is a file beside it
    for kind in ("overlay_", "assembly_map_"):
        assert sum(n.startswith(kind) for n in links) == len(result.sources)
    images = re.findall(r"<img[^>]*src='([^']+)'", page)
    assert images.count("solution.png") == 1
    thumbs = [s for s in images if s.startswith("data:image/jpeg;base64,")]
    assert len(thumbs) == len(result.sources) and all(len(t) < 200_000 for t in thumbs)
    assert not any(s.startswith(("overlay_", "assembly_map_")) for s in images)
    assert "2 x 2 loops closed" in page and "dear and blocked" in page and "Frame cycle" in page and "Timings" in page
    assert len(page) < 500_000

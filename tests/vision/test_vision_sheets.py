"""`rdbot map markers`: the PDF, rasterised at 300 dpi by PDFium, decodes to the right ids at true size."""

from __future__ import annotations

import numpy as np
import pytest

from rdbot.cli import main
from rdbot.sites import demo_site
from rdbot.vision import detect

pdfium = pytest.importorskip("pypdfium2", reason="pypdfium2 rasterises the PDF (pip install pypdfium2)")
DPI = 300


def _pages(path):
    document = pdfium.PdfDocument(path)
    try:
        for page in document:
            yield page.get_size(), np.asarray(page.render(scale=DPI / 72).to_pil().convert("L"))
    finally:
        document.close()


def test_each_page_holds_its_marker_at_the_printed_size(tmp_path, capsys):
    out = tmp_path / "markers.pdf"
    assert main(["map", "markers", "floor-f", "-o", str(out), "--ids", "29,24,201"]) == 0
    assert "3 markers of site floor-f on 3 A4 pages" in capsys.readouterr().out
    side_mm = demo_site().marker_side_m * 1000
    found = []
    for (width_pt, height_pt), image in _pages(out):
        assert (width_pt, height_pt) == (pytest.approx(595.3, abs=0.5), pytest.approx(841.9, abs=0.5))  # A4
        (sighting,) = detect(image, None, 0.15)
        corners = np.array(sighting.corners)
        sides_mm = np.linalg.norm(corners - np.roll(corners, 1, axis=0), axis=1) / DPI * 25.4
        assert np.abs(sides_mm - side_mm).max() <= 1.0, sides_mm
        found.append(sighting.marker_id)
    assert found == [29, 24, 201]


def test_small_markers_share_a_page(tmp_path):
    site = tmp_path / "site.toml"
    shipped = (demo_site().source).read_text()
    site.write_text(shipped.replace("marker_side_m = 0.15", "marker_side_m = 0.05")
                    .replace('geometry = "geometry.toml"', f'geometry = "{demo_site().geometry_path}"'))
    out = tmp_path / "small.pdf"
    assert main(["map", "markers", str(site), "-o", str(out)]) == 0
    pages = list(_pages(out))
    assert len(pages) < len(demo_site().markers) / 4
    ids = sorted(s.marker_id for _, image in pages for s in detect(image, None, 0.05))
    assert ids == sorted(demo_site().markers)


@pytest.mark.parametrize(("argv", "needle"), [
    (["--ids", "29,7"], "--ids: no marker 7 in site floor-f"),
    (["--ids", "x"], "--ids: expected marker ids separated by commas"),
    (["--dpi", "10"], "--dpi must be from 72 to 1200"),
])
def test_bad_requests_are_one_line(tmp_path, capsys, argv, needle):
    assert main(["map", "markers", "floor-f", "-o", str(tmp_path / "m.pdf"), *argv]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1

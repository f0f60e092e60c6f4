"""The OpenAPI pages /docs and /redoc work offline: their scripts and styles come from this server."""

import re
from urllib.parse import urlsplit

import pytest
from playwright.sync_api import Page, Route, expect

_ASSET = re.compile(r'<(?:script|link)[^>]*(?:src|href)="([^"]+)"')


@pytest.mark.parametrize("page_path", ["/docs", "/redoc"])
def test_docs_pages_load_their_assets_from_this_server(client, page_path):
    page = client.get(page_path)
    assert page.status_code == 200 and "text/html" in page.headers["content-type"]
    assets = _ASSET.findall(page.text)
    assert assets, f"{page_path} names no script or style"
    for url in assets:
        assert not urlsplit(url).netloc, f"{page_path} loads {url} from another host"
        assert client.get(url).status_code == 200, url
    policy = page.headers["content-security-policy"]
    assert "http" not in policy, f"{page_path} allows another host: {policy}"


def test_docs_page_lists_the_operations_with_no_internet(page: Page, live_sim, artifacts):
    foreign: list[str] = []

    def local_only(route: Route) -> None:
        if urlsplit(route.request.url).hostname == "127.0.0.1":
            route.continue_()
        else:
            foreign.append(route.request.url)
            route.abort()

    page.route("**/*", local_only)
    page.goto(f"{live_sim.url}/docs")
    expect(page.locator(".opblock-summary-path", has_text="/status")).to_be_visible()
    expect(page.locator(".opblock-summary-path", has_text="/auth")).to_be_visible()
    expect(page.get_by_role("heading", name=re.compile("R.D robot"))).to_be_visible()
    page.screenshot(path=artifacts / "11-docs.png")
    assert foreign == []

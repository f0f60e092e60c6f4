"""The dashboard in a real browser (Debian's Chromium): a staff member's delivery and a patient's."""

import re

from playwright.sync_api import Page, expect

PHONE = {"width": 390, "height": 844}


def staff_logs_in(page: Page, url: str) -> None:
    page.goto(url)
    form = page.locator("#staff-login")
    form.get_by_label("Username").fill("admin")
    form.get_by_label("Password").fill("robot2024")
    form.get_by_role("button", name="Log in").click()
    expect(page.locator("#link")).to_have_text("live")


def test_staff_orders_sees_the_robot_move_and_confirms_loading(page: Page, live_ward, artifacts):
    page.set_viewport_size({"width": 1280, "height": 900})
    page.goto(live_ward.url)
    expect(page.get_by_role("heading", name="Log in to the delivery robot")).to_be_visible()
    page.screenshot(path=artifacts / "01-login.png")
    staff_logs_in(page, live_ward.url)
    expect(page.locator("#warnings")).to_contain_text("staff admin")

    page.locator("#order-form").get_by_label("Room").select_option("F-041")
    page.get_by_role("button", name="Order").click()
    expect(page.locator("#queue")).to_contain_text("F-041")
    expect(page.locator("#state")).to_have_text("waiting to be loaded")
    loaded = page.get_by_role("button", name="Loaded")
    expect(loaded).to_be_enabled()
    page.screenshot(path=artifacts / "02-staff-waiting-loading.png")
    loaded.click()
    expect(page.locator("#state")).to_have_text("going to the room")

    start = live_ward.service.x
    expect(page.locator("#position")).not_to_have_text(re.compile(r"^4\.00 m"))
    expect(page.locator("#position")).to_have_text(re.compile(r"^1\d\.\d\d m"))
    assert live_ward.service.x > start
    page.screenshot(path=artifacts / "03-staff-robot-moving.png")
    expect(page.locator("#state")).to_have_text("waiting for the code", timeout=20_000)


def test_patient_sees_only_their_delivery_types_the_code_and_the_hatch_opens(
    page: Page, live_ward, artifacts
):
    service = live_ward.service
    staff = page.context.browser.new_context().new_page()
    staff_logs_in(staff, live_ward.url)
    staff.locator("#order-form").get_by_label("Room").select_option("F-032")
    staff.get_by_role("button", name="Order").click()
    expect(staff.locator("#queue")).to_contain_text("F-032")
    staff.locator("#order-form").get_by_label("Room").select_option("F-024")
    staff.get_by_role("button", name="Order").click()
    expect(staff.locator("#queue")).to_contain_text("F-024")

    page.set_viewport_size(PHONE)
    page.goto(live_ward.url)
    form = page.locator("#patient-login")
    form.get_by_label("Room").fill("F-024")
    form.get_by_label("PIN").fill("0024")
    form.get_by_role("button", name="Log in").click()
    expect(page.locator("#mine-status")).to_contain_text("waiting, position 1")
    code = page.locator("#my-code")
    expect(code).to_have_text(re.compile(r"^\d{6}$"))
    my_code = code.inner_text()
    first = next(r for r in service.rows.values() if r["room"] == "F-032")
    assert first["code"] not in page.content() and "F-032" not in page.locator("#robot-view").inner_text()
    page.screenshot(path=artifacts / "04-patient-waiting.png", full_page=True)

    serve_first_delivery(staff, service)
    expect(staff.locator("#state")).to_have_text("waiting to be loaded", timeout=30_000)
    staff.get_by_role("button", name="Loaded").click()
    expect(page.locator("#mine-status")).to_contain_text("type your code", timeout=30_000)
    page.screenshot(path=artifacts / "05-patient-keypad.png", full_page=True)
    for key in "999999*":
        page.get_by_role("button", name=f"Key {key}", exact=True).click()
    expect(page.locator("#keypad-typed")).to_have_text("")
    assert service.hatch == "locked"
    for key in my_code + "*":
        page.get_by_role("button", name=f"Key {key}", exact=True).click()
    expect(page.locator("#mine-status")).to_have_text("Delivered. Enjoy your meal!", timeout=10_000)
    assert (
        service.rows[next(i for i, r in service.rows.items() if r["room"] == "F-024")]["status"]
        == "delivered"
    )
    page.screenshot(path=artifacts / "06-patient-delivered.png", full_page=True)


def serve_first_delivery(staff: Page, service) -> None:
    """Staff load the first order (F-032) and the ward's scripted patient there types its code."""
    expect(staff.locator("#state")).to_have_text("waiting to be loaded", timeout=30_000)
    staff.get_by_role("button", name="Loaded").click()
    expect(staff.locator("#state")).to_have_text("waiting for the code", timeout=30_000)
    first = service.machine.current_order
    for key in first.code + "*":
        staff.locator("#keypad").get_by_role("button", name=f"Key {key}", exact=True).click()


def test_french_labels_and_a_phone_sized_screen(page: Page, live_ward, artifacts):
    page.set_viewport_size(PHONE)
    page.goto(live_ward.url)
    page.get_by_label("Language").select_option("fr")
    expect(page.get_by_role("heading", name="Connexion au robot de livraison")).to_be_visible()
    expect(page.locator("#staff-login button")).to_have_text("Se connecter")
    page.screenshot(path=artifacts / "07-login-fr-phone.png", full_page=True)
    page.reload()
    expect(page.locator("#staff-login button")).to_have_text("Se connecter")
    page.get_by_label("Langue").select_option("en")
    staff_logs_in(page, live_ward.url)
    width = page.evaluate("document.documentElement.scrollWidth")
    assert width <= PHONE["width"]
    page.screenshot(path=artifacts / "08-staff-phone.png", full_page=True)


def test_alerts_catch_the_eye(page: Page, live_ward, artifacts):
    staff_logs_in(page, live_ward.url)
    page.locator("#order-form").get_by_label("Room").select_option("F-024")
    page.get_by_role("button", name="Order").click()
    expect(page.locator("#queue")).to_contain_text("F-024")
    page.get_by_role("button", name="Cancel").click()
    expect(page.get_by_role("alert")).to_contain_text("cancelled by admin")
    page.screenshot(path=artifacts / "09-staff-alert.png")

"""The dashboard in a real browser (Debian's Chromium) over the real simulation of floor-f."""

from playwright.sync_api import Page, expect

PHONE = {"width": 390, "height": 844}
SLOW = 60_000  # ms: the robot drives the simulated floor at 10x real time on a shared machine


def staff_logs_in(page: Page, url: str) -> None:
    page.goto(url)
    form = page.locator("#staff-login")
    form.get_by_label("Username").fill("admin")
    form.get_by_label("Password").fill("robot2024")
    form.get_by_role("button", name="Log in").click()
    expect(page.locator("#link")).to_have_text("live")
    page.wait_for_load_state("networkidle")  # the plan's walls too, before any screenshot


def staff_orders(page: Page, room: str) -> None:
    page.locator("#order-form").get_by_label("Room").select_option(room)
    page.get_by_role("button", name="Order").click()
    expect(page.locator("#queue")).to_contain_text(room)


def test_staff_orders_sees_the_robot_move_and_confirms_loading(page: Page, live_sim, artifacts):
    page.set_viewport_size({"width": 1280, "height": 900})
    page.goto(live_sim.url)
    expect(page.get_by_role("heading", name="Log in to the delivery robot")).to_be_visible()
    page.screenshot(path=artifacts / "01-login.png")
    staff_logs_in(page, live_sim.url)
    expect(page.locator("#warnings")).to_contain_text("staff admin")

    staff_orders(page, "F-032")
    loaded = page.get_by_role("button", name="Loaded")
    expect(loaded).to_be_enabled(timeout=SLOW)
    expect(page.locator("#state")).to_have_text("waiting to be loaded")
    page.screenshot(path=artifacts / "02-staff-waiting-loading.png")
    loaded.click()
    expect(page.locator("#state")).to_have_text("going to the room", timeout=SLOW)

    start = page.locator("#position").inner_text()
    expect(page.locator("#position")).not_to_have_text(start, timeout=SLOW)  # the pose streams in
    page.screenshot(path=artifacts / "03-staff-robot-moving.png")
    code = live_sim.order_row("F-032")["code"]
    page.reload()  # a reloaded page still shows the order's code (it is not in the live snapshot)
    expect(page.locator("#queue")).to_contain_text(code)
    expect(page.locator("#state")).to_have_text("waiting for the code", timeout=SLOW)
    assert live_sim.order_row("F-032")["loaded_by"] == "admin"


def test_patient_sees_only_their_delivery_types_the_code_and_the_hatch_opens(page: Page, live_sim, artifacts):
    staff = page.context.browser.new_context().new_page()
    staff_logs_in(staff, live_sim.url)
    staff_orders(staff, "F-030")
    staff_orders(staff, "F-032")
    other_code = live_sim.order_row("F-032")["code"]

    page.set_viewport_size(PHONE)
    page.goto(live_sim.url)
    form = page.locator("#patient-login")
    form.get_by_label("Room").fill("F-030")
    form.get_by_label("PIN").fill("0030")
    form.get_by_role("button", name="Log in").click()
    page.wait_for_load_state("networkidle")
    my_code = live_sim.order_row("F-030")["code"]
    expect(page.locator("#my-code")).to_have_text(my_code)
    expect(page.locator("#mine-status")).to_have_text("Your meal is being prepared in the kitchen.")
    expect(page.locator("#code-hint")).to_be_visible()
    visible = page.locator("#robot-view").inner_text()
    assert "F-032" not in visible and other_code not in page.content()
    page.screenshot(path=artifacts / "04-patient-waiting.png", full_page=True)

    expect(staff.get_by_role("button", name="Loaded")).to_be_enabled(timeout=SLOW)
    staff.get_by_role("button", name="Loaded").click()
    expect(page.locator("#mine-status")).to_contain_text("type your code", timeout=SLOW)
    page.screenshot(path=artifacts / "05-patient-keypad.png", full_page=True)
    for key in "999999*":
        page.get_by_role("button", name=f"Key {key}", exact=True).click()
    expect(page.locator("#keypad-typed")).to_have_text("")
    assert live_sim.sim.service.snapshot()["hatch"] == "locked"
    for key in my_code + "*":
        page.get_by_role("button", name=f"Key {key}", exact=True).click()
    expect(page.locator("#hatch")).to_have_text("open", timeout=SLOW)
    page.screenshot(path=artifacts / "06-patient-hatch-open.png", full_page=True)
    expect(page.locator("#mine-status")).to_have_text("Delivered. Enjoy your meal!", timeout=SLOW)
    assert live_sim.order_row("F-030")["status"] == "delivered"
    assert "F-032" not in page.locator("#robot-view").inner_text() and other_code not in page.content()
    page.screenshot(path=artifacts / "07-patient-delivered.png", full_page=True)


def test_french_labels_and_a_phone_sized_screen(page: Page, live_sim, artifacts):
    page.set_viewport_size(PHONE)
    page.goto(live_sim.url)
    page.get_by_label("Language").select_option("fr")
    expect(page.get_by_role("heading", name="Connexion au robot de livraison")).to_be_visible()
    expect(page.locator("#staff-login button")).to_have_text("Se connecter")
    page.screenshot(path=artifacts / "08-login-fr-phone.png", full_page=True)
    page.reload()
    expect(page.locator("#staff-login button")).to_have_text("Se connecter")
    page.get_by_label("Langue").select_option("en")
    staff_logs_in(page, live_sim.url)
    assert page.evaluate("document.documentElement.scrollWidth") <= PHONE["width"]
    page.screenshot(path=artifacts / "09-staff-phone.png", full_page=True)
    page.get_by_label("Language").select_option("fr")
    expect(page.locator("#warnings")).to_contain_text("démonstration actifs : personnel admin")
    expect(page.locator("#loaded")).to_have_text("Chargé")


def test_alerts_catch_the_eye(page: Page, live_sim, artifacts):
    page.set_viewport_size({"width": 1280, "height": 900})
    staff_logs_in(page, live_sim.url)
    staff_orders(page, "F-024")
    page.get_by_role("button", name="Cancel").click()
    expect(page.get_by_role("alert")).to_contain_text("cancelled by admin")
    expect(page.locator("#toasts")).to_contain_text("Delivery cancelled")
    page.screenshot(path=artifacts / "10-staff-alert.png")

"""The web page in a real headless browser (Debian's chromium, driven by Selenium).

The browser, its driver and the served page are fixtures of tests/conftest.py
(`browser_binaries`, `chrome`, `web_server`)."""

import json

import pytest
from service_helpers import wait_until

from app.storage import open_store
from app.worker import work_once, worker_id
from optimizer import resolve_spec


@pytest.fixture
def server_with_a_run(tmp_path, web_server):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    spec = resolve_spec({"preset": "thesis", "algorithm": {"population": 12, "generations": 4, "seed": 2}})
    run = store.create_run(spec.model_dump(mode="json"), "browser-test", 4)
    assert work_once(store, worker_id(), 10.0) == "succeeded"
    queued = store.create_run(spec.model_dump(mode="json"), "waiting", 4)
    with web_server(url, tmp_path) as base:
        yield base, run.id, queued.id, store


def test_page_lists_runs_shows_and_downloads_designs(chrome, server_with_a_run, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    base, run_id, queued_id, store = server_with_a_run
    downloads = tmp_path / "downloads"
    driver = chrome(downloads)
    driver.get(base + "/")
    wait = WebDriverWait(driver, 30)
    wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "tr.run")) == 2)
    rows = {r.get_attribute("data-id"): r for r in driver.find_elements(By.CSS_SELECTOR, "tr.run")}
    assert "succeeded" in rows[run_id].text and "queued" in rows[queued_id].text
    rows[run_id].click()
    wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "circle.pt")) == len(store.front(run_id)))
    point = driver.find_elements(By.CSS_SELECTOR, "circle.pt")[0]
    ActionChains(driver).move_to_element(point).perform()
    wait.until(lambda d: "kappa_t" in d.find_element(By.ID, "detail").text)
    assert "l0" in driver.find_element(By.ID, "detail").text
    # the run's fields and its history (one row per generation, the objectives' best values)
    assert run_id in driver.find_element(By.ID, "run-fields").text
    wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "#history tbody tr")) == len(store.history(run_id)))
    assert "hypervolume" in driver.find_element(By.CSS_SELECTOR, "#history thead").text
    driver.save_screenshot(str(tmp_path.parent / "web-page.png"))
    point = driver.find_elements(By.CSS_SELECTOR, "circle.pt")[0]
    point.click()  # inspects the design; its design file is one of the inspection's downloads
    box = driver.find_element(By.ID, "inspect")
    wait.until(lambda d: box.get_attribute("data-run") == run_id and box.get_attribute("data-member") is not None)
    member = int(box.get_attribute("data-member"))
    driver.find_element(By.ID, "dl-design").click()
    files = wait_until(lambda: [f for f in downloads.glob("design-*.json")], 30, what="the download")
    assert files[0].name == f"design-{run_id[:8]}-{member}.json"
    assert json.loads(files[0].read_text()) == store.front(run_id)[member]["design"]
    # live progress: a state change in the store shows up without reloading
    store.request_cancel(queued_id)
    wait.until(lambda d: "cancelled" in d.find_element(By.CSS_SELECTOR, f'tr.run[data-id="{queued_id}"]').text)
    # the per-run buttons: cancel is off for a finished run
    row = driver.find_element(By.CSS_SELECTOR, f'tr.run[data-id="{queued_id}"]')
    wait.until(lambda d: not row.find_element(By.CSS_SELECTOR, "button.cancel").is_enabled())

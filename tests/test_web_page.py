"""The web page in a real headless browser (Debian's chromium, driven by Selenium)."""

import json
import os
import shutil
import subprocess
import tempfile

import pytest
from service_helpers import served, wait_until

from app.storage import open_store
from app.worker import work_once, worker_id
from optimizer import resolve_spec

CHROMIUM, DRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


@pytest.fixture(scope="module")
def browser_binaries():
    if not (os.path.exists(CHROMIUM) and os.path.exists(DRIVER)):  # a fresh machine: Debian's packages
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        subprocess.run(["apt-get", "update", "-qq"], check=True, env=env, capture_output=True)
        subprocess.run(["apt-get", "install", "-y", "-qq", "chromium", "chromium-driver"], check=True, env=env,
                       capture_output=True)
    assert os.path.exists(CHROMIUM) and os.path.exists(DRIVER)
    return CHROMIUM, DRIVER


@pytest.fixture
def server_with_a_run(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    spec = resolve_spec({"preset": "thesis", "algorithm": {"population": 12, "generations": 4, "seed": 2}})
    run = store.create_run(spec.model_dump(mode="json"), "browser-test", 4)
    assert work_once(store, worker_id(), 10.0) == "succeeded"
    queued = store.create_run(spec.model_dump(mode="json"), "waiting", 4)
    with served(url, 0, tmp_path) as (base, _proc):
        yield base, run.id, queued.id, store


def test_page_lists_runs_shows_and_downloads_designs(browser_binaries, server_with_a_run, tmp_path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    chromium, driver_path = browser_binaries
    base, run_id, queued_id, store = server_with_a_run
    downloads = tmp_path / "downloads"
    downloads.mkdir()
    profile = tempfile.mkdtemp(prefix="smg-chrome-")
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                 "--no-first-run", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", f"--user-data-dir={profile}", "--window-size=1300,1000"):
        opts.add_argument(flag)
    opts.add_experimental_option("prefs", {"download.default_directory": str(downloads),
                                           "download.prompt_for_download": False})
    driver = webdriver.Chrome(service=Service(driver_path), options=opts)
    try:
        driver.execute_cdp_cmd("Page.setDownloadBehavior", {"behavior": "allow", "downloadPath": str(downloads)})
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
        driver.save_screenshot(str(tmp_path.parent / "web-page.png"))
        point = driver.find_elements(By.CSS_SELECTOR, "circle.pt")[0]
        point.click()
        files = wait_until(lambda: [f for f in downloads.glob("design-*.json")], 30, what="the download")
        member = json.loads(files[0].read_text())
        assert member["run"] == run_id and member["design"]["l0"] == store.front(run_id)[member["member"]]["l0"]
        # live progress: a state change in the store shows up without reloading
        store.request_cancel(queued_id)
        wait.until(lambda d: "cancelled" in d.find_element(By.CSS_SELECTOR, f'tr.run[data-id="{queued_id}"]').text)
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)

"""Shared fixtures: a real PostgreSQL server, installed and started by the tests themselves."""

from __future__ import annotations

import glob
import os
import shutil
import subprocess
import tempfile
import time

import pytest
from service_helpers import free_port


def _pg_bin() -> str:
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
    if not found:  # a fresh machine: install Debian's server (CI runs as root)
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        subprocess.run(["apt-get", "update", "-qq"], check=True, env=env, capture_output=True)
        subprocess.run(["apt-get", "install", "-y", "-qq", "postgresql"], check=True, env=env, capture_output=True)
        found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
    if not found:
        raise RuntimeError("PostgreSQL could not be installed (apt-get install postgresql)")
    return os.path.dirname(found[-1])


def _as_postgres(*cmd, **kw):
    if os.geteuid() == 0:
        cmd = ("runuser", "-u", "postgres", "--", *cmd)
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)


@pytest.fixture(scope="session")
def postgres_url():
    """A PostgreSQL server on a free loopback port for this test session: its SQLAlchemy URL."""
    bindir = _pg_bin()
    root = tempfile.mkdtemp(prefix="smg-pg-")
    data, sock = os.path.join(root, "data"), os.path.join(root, "sock")
    os.makedirs(sock)
    if os.geteuid() == 0:
        shutil.chown(root, "postgres")
        shutil.chown(sock, "postgres")
    port = free_port()
    _as_postgres(f"{bindir}/initdb", "-D", data, "--auth=trust", "-U", "postgres", "-E", "UTF8")
    _as_postgres(f"{bindir}/pg_ctl", "-D", data, "-l", os.path.join(root, "log"), "-w", "-t", "60", "-o",
                 f"-p {port} -k {sock} -c listen_addresses=127.0.0.1 -c fsync=off", "start")
    try:
        for _ in range(50):
            try:
                _as_postgres(f"{bindir}/createdb", "-h", "127.0.0.1", "-p", str(port), "-U", "postgres", "smg")
                break
            except subprocess.CalledProcessError:
                time.sleep(0.2)
        yield f"postgresql+psycopg://postgres@127.0.0.1:{port}/smg"
    finally:
        _as_postgres(f"{bindir}/pg_ctl", "-D", data, "-m", "fast", "stop")
        shutil.rmtree(root, ignore_errors=True)


# -- the web page in a real browser (tests/test_web_page.py, tests/test_web_xss.py) -------------

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


@pytest.fixture(scope="session")
def browser_binaries():
    """Debian's chromium and chromedriver, installed with apt-get on a fresh machine."""
    if not (os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)):
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        subprocess.run(["apt-get", "update", "-qq"], check=True, env=env, capture_output=True)
        subprocess.run(["apt-get", "install", "-y", "-qq", "chromium", "chromium-driver"], check=True, env=env,
                       capture_output=True)
    assert os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)
    return CHROMIUM, CHROMEDRIVER


@pytest.fixture
def chrome(browser_binaries, tmp_path):
    """A factory of headless Chrome drivers (downloads into `downloads`); all quit afterwards."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    chromium, driver_path = browser_binaries
    drivers, profiles = [], []

    def make(downloads=None, network_log: bool = False):
        downloads = downloads or tmp_path / "downloads"
        os.makedirs(downloads, exist_ok=True)
        profile = tempfile.mkdtemp(prefix="smg-chrome-")
        profiles.append(profile)
        opts = webdriver.ChromeOptions()
        opts.binary_location = chromium
        for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                     "--no-first-run", "--disable-background-networking", "--disable-component-update",
                     "--disable-sync", f"--user-data-dir={profile}", "--window-size=1300,1000"):
            opts.add_argument(flag)
        opts.add_experimental_option("prefs", {"download.default_directory": str(downloads),
                                               "download.prompt_for_download": False})
        if network_log:
            opts.set_capability("goog:loggingPrefs", {"performance": "ALL"})
        driver = webdriver.Chrome(service=Service(driver_path), options=opts)
        drivers.append(driver)
        driver.execute_cdp_cmd("Page.setDownloadBehavior", {"behavior": "allow", "downloadPath": str(downloads)})
        return driver

    yield make
    for d in drivers:
        d.quit()
    for p in profiles:
        shutil.rmtree(p, ignore_errors=True)


@pytest.fixture
def web_server(monkeypatch):
    """A context manager `web_server(db_url, cwd, token=None)`: `smg serve` without workers (the API
    and the web page, tests/service_helpers.served) with that API token or none; yields the base URL."""
    import contextlib

    from service_helpers import served

    @contextlib.contextmanager
    def serve(url: str, cwd, token: str | None = None):
        if token:
            monkeypatch.setenv("SMG_API_TOKEN", token)
        else:
            monkeypatch.delenv("SMG_API_TOKEN", raising=False)
        with served(url, 0, cwd) as (base, _proc):
            yield base

    return serve

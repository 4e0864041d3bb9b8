"""`wingbeat serve` in a real browser: headless Chromium (Debian's `chromium`) driven by
Playwright for Python. Run by `.ci/run`; outside CI a missing Chromium or Playwright skips the
tests, saying so (under CI it fails them).

    WINGBEAT_BIN=target/release/wingbeat python -m pytest tests/browser
"""

import os
import pathlib
import shutil
import subprocess

import pytest

REPOSITORY = pathlib.Path(__file__).resolve().parents[2]
BINARY = os.environ.get("WINGBEAT_BIN", str(REPOSITORY / "target" / "release" / "wingbeat"))
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
SHOTS = pathlib.Path(os.environ.get("WINGBEAT_SCREENSHOTS", REPOSITORY / "target" / "browser-screenshots"))


def missing(reason):
    if os.environ.get("CI"):
        pytest.fail(reason)
    pytest.skip(reason)


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        missing("no chromium (apt-get install chromium)")
    if not pathlib.Path(BINARY).exists():
        missing(f"no wingbeat program at {BINARY} (cargo build --release, or set WINGBEAT_BIN)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing("no playwright (pip install playwright)")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield browser
        browser.close()


def run(*args, **kwargs):
    out = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True, **kwargs)
    assert out.returncode == 0, f"wingbeat {' '.join(map(str, args))}: {out.stdout}\n{out.stderr}"
    return out


@pytest.fixture
def served(tmp_path):
    """A database with a finished coarse sweep whose description is markup, and `wingbeat serve`
    over it; yields (base URL, database path)."""
    db = tmp_path / "serve.db"
    sweep = tmp_path / "xss.toml"
    sweep.write_text('name = "xss"\ndescription = "<script>alert(1)</script>"\n[grid]\n'
                     "speed_mps = [4, 10, 16]\nclimb_deg = 0\n[problem]\nlevels = 2\n"
                     "[model]\ntime_steps = 100\nstrips = 8\n")
    run("sweep", "run", sweep, "--db", db)
    server = subprocess.Popen([BINARY, "serve", "--db", db, "--port", "0"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # The first line names the address with the server's token: http://127.0.0.1:PORT/?token=T
    line = server.stdout.readline()
    url = next((w for w in line.split() if w.startswith("http://")), None)
    if url is None:
        server.kill()
        pytest.fail(f"wingbeat serve did not start: {line} {server.communicate()}")
    base, token = url.split("/?token=")
    yield Served(base, db, token)
    server.terminate()
    server.wait(timeout=10)


class Served:
    """A running server: its base URL, its database and its token."""

    def __init__(self, base, db, token):
        self.base, self.db, self.token = base, db, token

    def __iter__(self):
        return iter((self.base, self.db))

    def open(self, page, path="/"):
        """The first visit of a page: the token in the address sets the page's cookie."""
        separator = "&" if "?" in path else "?"
        page.goto(f"{self.base}{path}{separator}token={self.token}")


def watched(browser):
    """A page whose console errors and dialogs are recorded."""
    page = browser.new_page()
    page.errors = []
    page.on("console", lambda m: page.errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: page.errors.append(str(e)))
    page.dialogs = []

    def dialog(d):
        page.dialogs.append(d.message)
        d.dismiss()
    page.on("dialog", dialog)
    return page


def shot(page, name):
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SHOTS / f"{name}.png"), full_page=True)


def test_from_the_power_curve_to_a_condition_to_an_animated_solution(browser, served):
    base, _ = served
    page = watched(browser)
    served.open(page, "/")
    assert page.locator("tr.sweep[data-name='xss'] td.done").inner_text() == "96"
    shot(page, "sweeps")
    page.click("a[href='/sweep/xss']")
    # The description is shown as text, and no script of the database's runs.
    assert page.locator("p.description").inner_text() == "<script>alert(1)</script>"
    assert "<script>alert(1)</script>" in page.locator("pre.definition").text_content()
    assert page.dialogs == []
    shot(page, "sweep")
    # The report's own figures of the grid (figure 5 for speeds at one climb angle), on a page
    # of their own.
    page.click("a.report-figures")
    page.wait_for_url("**/sweep/xss/figures")
    assert page.locator("div.figure-report svg").count() >= 2
    page.go_back()
    # A point of the power curve links to its condition.
    page.locator("div.figure svg a").nth(1).click()
    page.wait_for_url("**/sweep/xss/condition/*")
    assert "10 m/s" in page.locator("h1").inner_text()
    assert page.locator("table.global tr").count() == 2
    shot(page, "condition")
    page.locator("table.global a").first.click()
    page.wait_for_url("**/solution/*")
    # The animation runs: its clock advances.
    clock = "document.querySelector('div.animation svg').getCurrentTime()"
    first = page.evaluate(clock)
    page.wait_for_timeout(500)
    assert page.evaluate(clock) > first
    assert page.evaluate("document.querySelector('div.animation svg').animationsPaused()") is False
    assert page.locator("svg.budget rect").count() == 5
    shot(page, "solution")
    assert page.errors == [], page.errors


def test_the_sweeps_page_follows_a_running_sweep_without_a_reload(browser, served, tmp_path):
    base, db = served
    sweep = tmp_path / "running.toml"
    sweep.write_text('name = "running"\n[grid]\nspeed_mps = [2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22]\nclimb_deg = 0\n'
                     "[problem]\nlevels = 3\n[model]\ntime_steps = 200\nstrips = 16\n")
    runner = subprocess.Popen([BINARY, "sweep", "run", sweep, "--db", db, "--workers", "1"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        page = watched(browser)
        served.open(page, "/")
        done = page.locator("tr.sweep[data-name='running'] td.done")
        done.wait_for(timeout=10_000)
        assert "alive" in page.locator("p.runners").inner_text()
        page.evaluate("window.notReloaded = true")
        first = int(done.inner_text())
        page.wait_for_function(
            f"() => Number(document.querySelector(\"tr.sweep[data-name='running'] td.done\").textContent) > {first}",
            timeout=20_000)
        assert page.evaluate("window.notReloaded") is True
        shot(page, "sweeps-running")
        # The sweep's own page: its power curve grows as conditions finish, without a reload.
        page.goto(base + "/sweep/running")
        points = "document.querySelectorAll('div.figure svg a').length"
        page.evaluate("window.notReloaded = true")
        first = page.evaluate(points)
        page.wait_for_function(f"() => {points} > {first}", timeout=30_000)
        assert page.evaluate("window.notReloaded") is True
        shot(page, "sweep-running")
        assert page.errors == [], page.errors
    finally:
        runner.terminate()
        runner.wait(timeout=30)


def test_the_sql_box_reads_and_refuses_writes(browser, served):
    base, db = served
    page = watched(browser)
    served.open(page, "/query")
    # The examples are docs/database.md's, each a link that runs it.
    assert page.locator("ul.examples li").count() >= 8
    page.click("ul.examples li >> nth=0 >> a")
    assert page.locator("table.result tr").count() >= 1
    page.goto(base + "/query")
    page.fill("textarea[name=sql]", "SELECT COUNT(*) AS n FROM jobs")
    page.click("button[type=submit]")
    assert page.locator("table.result td").first.inner_text() == "96"
    page.fill("textarea[name=sql]", "DELETE FROM jobs")
    page.click("button[type=submit]")
    assert "refused" in page.locator("p.error").inner_text()
    shot(page, "query-refused")
    # Nothing was written.
    out = run("query", "SELECT COUNT(*) AS n FROM jobs", "--db", db, "--csv").stdout
    assert out.split() == ["n", "96"]
    with page.expect_download() as download:
        page.goto(base + "/query")
        page.fill("textarea[name=sql]", "SELECT name FROM sweeps")
        page.click("button[type=submit]")
        page.click("text=CSV")
    assert pathlib.Path(download.value.path()).read_text() == "name\nxss\n"
    assert page.errors == [], page.errors


def test_a_remote_bind_is_refused_without_allow_remote(served):
    out = subprocess.run([BINARY, "serve", "--bind", "0.0.0.0", "--port", "0"],
                         capture_output=True, text=True, timeout=10)
    assert out.returncode == 2 and "--allow-remote" in out.stderr and "ssh -L" in out.stderr

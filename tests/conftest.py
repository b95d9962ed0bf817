import os

# Selenium Manager would try the internet at every driver start (TESTING.md)
os.environ.setdefault("SE_OFFLINE", "true")


def pytest_setup_options():
    """Chromium options for dash[testing]: Debian's binary, quiet, no outside network,
    --no-sandbox because the tests run as root, a laptop-sized window."""
    from selenium.webdriver.chrome.options import Options

    options = Options()
    options.binary_location = "/usr/bin/chromium"
    for flag in ("--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--disable-default-apps",
                 "--disable-extensions", "--disable-quic", "--no-sandbox",
                 "--disable-dev-shm-usage", "--window-size=1280,1024",
                 "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE localhost, EXCLUDE 127.0.0.1"):
        options.add_argument(flag)
    return options

"""Debian's Chromium driven by Playwright's Python package (never a downloaded browser build).

The flags keep Chromium off the network (this machine has none) and headless as root.

``context_without_frame_cookies`` is the Safari case in Chromium: no cookie and no site data at
all for one site while it is embedded under another, enforced by Chromium's own cookie settings
(a content-settings block rule written into the profile before start), i.e. below the cookie
store. Chromium's flags cannot do this (``--disable-features=PartitionedCookies`` leaves
partitioned cookies working), and stripping ``Set-Cookie`` in a Playwright route does not either
(``route.fetch()`` stores the response's cookies in the context's jar anyway).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run",
]
BLOCK = 2  # ContentSetting CONTENT_SETTING_BLOCK


# Sets a partitioned probe cookie from the page, reads document.cookie back, deletes the probe:
# "" where the frame keeps no cookie at all, "shiplab_probe=1…" where it keeps partitioned ones.
PROBE_JS = """() => {
  document.cookie = 'shiplab_probe=1; Path=/; Secure; SameSite=None; Partitioned';
  const seen = document.cookie;
  document.cookie = 'shiplab_probe=; Path=/; Secure; SameSite=None; Partitioned; Max-Age=0';
  return seen;
}"""


def write_frame_cookie_block(profile_dir: Path, embedded_origin: str, top_origin: str) -> None:
    """A profile whose cookie rule blocks ``embedded_origin``'s cookies and storage whenever the
    top-level page is on ``top_origin`` (primary pattern = the cookie's site, secondary = the
    top-level site); the same site opened top-level keeps its cookies (a new window works)."""
    prefs = {"profile": {"content_settings": {"exceptions": {"cookies": {
        f"{embedded_origin},{top_origin}": {"setting": BLOCK}}}}}}
    (profile_dir / "Default").mkdir(parents=True, exist_ok=True)
    (profile_dir / "Default" / "Preferences").write_text(json.dumps(prefs))


def context_without_frame_cookies(browser_type: Any, profile_dir: Path, embedded_origin: str,
                                  top_origin: str) -> Any:
    """A Chromium of its own (a persistent context on that profile); close it after use."""
    write_frame_cookie_block(profile_dir, embedded_origin, top_origin)
    return browser_type.launch_persistent_context(
        str(profile_dir), executable_path=str(CHROMIUM), args=CHROMIUM_ARGS, headless=True)
